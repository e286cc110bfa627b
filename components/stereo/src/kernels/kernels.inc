// The kernels, compiled once per ISA into namespace stereo::detail::STEREO_KERNEL_NAMESPACE.
// Plain loops are left to the auto-vectoriser (the file's -m flags pick the instruction set);
// the census matcher and the remap use intrinsics through the Lanes traits below, and the
// scalar build runs the very same algorithm on one-lane "vectors", so every path computes
// bit-identical results.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "kernels/kernels.hpp"

namespace stereo::detail::STEREO_KERNEL_NAMESPACE {
namespace {

// ---- demosaic ----------------------------------------------------------------------------

// Pixel kinds of a Bayer mosaic: R, G in a red row, G in a blue row, B.
enum Kind { kR = 0, kGr = 1, kGb = 2, kB = 3 };

// Kinds of (even column, odd column) of rows with even / odd y, for each pattern.
constexpr Kind kKinds[4][2][2] = {
    {{kR, kGr}, {kGb, kB}},  // rggb
    {{kB, kGb}, {kGr, kR}},  // bggr
    {{kGr, kR}, {kB, kGb}},  // grbg
    {{kGb, kB}, {kR, kGr}},  // gbrg
};

inline int reflect101(int i, int n) {
  if (n == 1) return 0;
  if (i < 0) i = -i;
  if (i >= n) i = 2 * n - 2 - i;
  return i;
}

// R, G, B of one pixel of kind K from its neighbourhood: c centre, h mean of left/right,
// v mean of up/down, x mean of the 4-neighbours, d mean of the diagonals.
template <int K>
inline void bilinear(int c, int h, int v, int x, int d, int& r, int& g, int& b) {
  if constexpr (K == kR) { r = c; g = x; b = d; }
  else if constexpr (K == kGr) { r = h; g = c; b = v; }
  else if constexpr (K == kGb) { r = v; g = c; b = h; }
  else { r = d; g = x; b = c; }
}

inline void bilinear_kind(Kind k, int c, int h, int v, int x, int d, int& r, int& g, int& b) {
  switch (k) {
    case kR: bilinear<kR>(c, h, v, x, d, r, g, b); break;
    case kGr: bilinear<kGr>(c, h, v, x, d, r, g, b); break;
    case kGb: bilinear<kGb>(c, h, v, x, d, r, g, b); break;
    default: bilinear<kB>(c, h, v, x, d, r, g, b); break;
  }
}

// One pixel with mirrored borders (used at the left and right columns).
inline void bilinear_at(ConstGrayView bayer, BayerPattern pattern, int x, int y, int& r, int& g, int& b) {
  const int w = bayer.width, hgt = bayer.height;
  const std::uint8_t* u = bayer.row(reflect101(y - 1, hgt));
  const std::uint8_t* p = bayer.row(y);
  const std::uint8_t* dn = bayer.row(reflect101(y + 1, hgt));
  const int xl = reflect101(x - 1, w), xr = reflect101(x + 1, w);
  const int c = p[x];
  const int h = (p[xl] + p[xr] + 1) >> 1;
  const int v = (u[x] + dn[x] + 1) >> 1;
  const int cross = (p[xl] + p[xr] + u[x] + dn[x] + 2) >> 2;
  const int diag = (u[xl] + u[xr] + dn[xl] + dn[xr] + 2) >> 2;
  bilinear_kind(kKinds[static_cast<int>(pattern)][y & 1][x & 1], c, h, v, cross, diag, r, g, b);
}

// Interior of one row: columns [1, w - 1). OUT(x, r, g, b) stores a pixel.
template <int KE, int KO, typename Out>
inline void bilinear_row(const std::uint8_t* __restrict u, const std::uint8_t* __restrict p,
                         const std::uint8_t* __restrict dn, int w, Out out) {
  for (int x = 1; x < w - 1; ++x) {
    const int c = p[x];
    const int h = (p[x - 1] + p[x + 1] + 1) >> 1;
    const int v = (u[x] + dn[x] + 1) >> 1;
    const int cross = (p[x - 1] + p[x + 1] + u[x] + dn[x] + 2) >> 2;
    const int diag = (u[x - 1] + u[x + 1] + dn[x - 1] + dn[x + 1] + 2) >> 2;
    int re, ge, be, ro, go, bo;
    bilinear<KE>(c, h, v, cross, diag, re, ge, be);
    bilinear<KO>(c, h, v, cross, diag, ro, go, bo);
    const bool odd = (x & 1) != 0;
    out(x, odd ? ro : re, odd ? go : ge, odd ? bo : be);
  }
}

template <typename Out>
void bilinear_rows(ConstGrayView bayer, BayerPattern pattern, int y0, int y1, Out&& make_out) {
  const int w = bayer.width, h = bayer.height;
  for (int y = y0; y < y1; ++y) {
    const std::uint8_t* u = bayer.row(reflect101(y - 1, h));
    const std::uint8_t* p = bayer.row(y);
    const std::uint8_t* dn = bayer.row(reflect101(y + 1, h));
    auto out = make_out(y);
    const Kind ke = kKinds[static_cast<int>(pattern)][y & 1][0];
    const Kind ko = kKinds[static_cast<int>(pattern)][y & 1][1];
    if (ke == kR) bilinear_row<kR, kGr>(u, p, dn, w, out);
    else if (ke == kGr) bilinear_row<kGr, kR>(u, p, dn, w, out);
    else if (ke == kGb) bilinear_row<kGb, kB>(u, p, dn, w, out);
    else bilinear_row<kB, kGb>(u, p, dn, w, out);
    (void)ko;
    for (int x : {0, w - 1}) {
      int r, g, b;
      bilinear_at(bayer, pattern, x, y, r, g, b);
      out(x, r, g, b);
    }
  }
}

void gray_lightness_rows(ConstGrayView bayer, BayerPattern pattern, GrayView gray, int y0, int y1) {
  bilinear_rows(bayer, pattern, y0, y1, [&](int y) {
    std::uint8_t* __restrict o = gray.row(y);
    return [o](int x, int r, int g, int b) {
      o[x] = static_cast<std::uint8_t>((std::max(std::max(r, g), b) + std::min(std::min(r, g), b)) >> 1);
    };
  });
}

void bgr_rows(ConstGrayView bayer, BayerPattern pattern, BgrView bgr, int y0, int y1) {
  bilinear_rows(bayer, pattern, y0, y1, [&](int y) {
    std::uint8_t* __restrict o = reinterpret_cast<std::uint8_t*>(bgr.row(y));
    return [o](int x, int r, int g, int b) {
      o[3 * x] = static_cast<std::uint8_t>(b);
      o[3 * x + 1] = static_cast<std::uint8_t>(g);
      o[3 * x + 2] = static_cast<std::uint8_t>(r);
    };
  });
}

// ---- features ------------------------------------------------------------------------------

// One census byte plane: bit k set where neighbour k is darker than the centre.
inline void census_plane(const std::uint8_t* __restrict mid, const std::uint8_t* const* nb, std::uint8_t* __restrict out,
                         int w) {
  const std::uint8_t* __restrict n0 = nb[0];
  const std::uint8_t* __restrict n1 = nb[1];
  const std::uint8_t* __restrict n2 = nb[2];
  const std::uint8_t* __restrict n3 = nb[3];
  const std::uint8_t* __restrict n4 = nb[4];
  const std::uint8_t* __restrict n5 = nb[5];
  const std::uint8_t* __restrict n6 = nb[6];
  const std::uint8_t* __restrict n7 = nb[7];
  for (int x = 0; x < w; ++x) {
    const std::uint8_t m = mid[x];
    out[x] = static_cast<std::uint8_t>((n0[x] < m) | (n1[x] < m) << 1 | (n2[x] < m) << 2 | (n3[x] < m) << 3 |
                                       (n4[x] < m) << 4 | (n5[x] < m) << 5 | (n6[x] < m) << 6 | (n7[x] < m) << 7);
  }
}

// The features of row y from the gray rows y - 2 .. y + 2 (clamped; columns replicated):
// intensity, Sobel x and y (/ 4, clamped to a signed byte) stored as G (int16_t, or uint8_t for
// the signed byte's bits), and the census as three byte planes (bits 0-7, 8-15, 16-23).
// `padded` is scratch of 5 * (w + 4) bytes.
template <typename G>
void feature_row(ConstGrayView gray, int y, std::uint8_t* padded, std::uint8_t* __restrict intensity, G* __restrict gx,
                 G* __restrict gy, std::uint8_t* const census[3]) {
  const int w = gray.width, h = gray.height;
  auto pad = [&](int k) { return padded + static_cast<std::size_t>(k) * static_cast<std::size_t>(w + 4) + 2; };
  for (int k = 0; k < 5; ++k) {
    const std::uint8_t* src = gray.row(std::clamp(y + k - 2, 0, h - 1));
    std::uint8_t* dst = pad(k);
    std::memcpy(dst, src, static_cast<std::size_t>(w));
    dst[-2] = dst[-1] = src[0];
    dst[w] = dst[w + 1] = src[w - 1];
  }
  const std::uint8_t* __restrict up = pad(1);
  const std::uint8_t* __restrict mid = pad(2);
  const std::uint8_t* __restrict dn = pad(3);
  std::memcpy(intensity, mid, static_cast<std::size_t>(w));
  // 16-bit arithmetic throughout (|Sobel| <= 1020), one output per loop: both loops
  // vectorise (a single loop over int temporaries writing three rows did not).
  for (int x = 0; x < w; ++x) {
    const auto sx = static_cast<std::int16_t>((up[x + 1] - up[x - 1]) + 2 * (mid[x + 1] - mid[x - 1]) +
                                              (dn[x + 1] - dn[x - 1]));
    gx[x] = static_cast<G>(std::clamp(static_cast<std::int16_t>(sx >> 2), std::int16_t{-128}, std::int16_t{127}));
  }
  for (int x = 0; x < w; ++x) {
    const auto sy = static_cast<std::int16_t>((dn[x - 1] + 2 * dn[x] + dn[x + 1]) - (up[x - 1] + 2 * up[x] + up[x + 1]));
    gy[x] = static_cast<G>(std::clamp(static_cast<std::int16_t>(sy >> 2), std::int16_t{-128}, std::int16_t{127}));
  }
  // Census bit k: neighbour k of the 5x5 window in row-major order, the centre left out; eight
  // neighbours per byte plane, each plane in one pass of byte compares.
  const std::uint8_t* nb[24];
  int bit = 0;
  for (int dy = 0; dy < 5; ++dy)
    for (int dx = -2; dx <= 2; ++dx)
      if (dy != 2 || dx != 0) nb[bit++] = pad(dy) + dx;
  for (int q = 0; q < 3; ++q) census_plane(mid, nb + 8 * q, census[q], w);
}

void feature_rows(ConstGrayView gray, FeatureImage& f, int y0, int y1) {
  const int w = gray.width;
  std::vector<std::uint8_t> padded(static_cast<std::size_t>(5 * (w + 4)));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(3 * w));
  std::uint8_t* const planes[3] = {bytes.data(), bytes.data() + w, bytes.data() + 2 * w};
  for (int y = y0; y < y1; ++y) {
    const std::size_t i = f.index(0, y);
    feature_row(gray, y, padded.data(), f.intensity.data() + i, f.gradient_x.data() + i, f.gradient_y.data() + i, planes);
    std::uint32_t* __restrict c = f.census.data() + i;
    const std::uint8_t* __restrict b0 = planes[0];
    const std::uint8_t* __restrict b1 = planes[1];
    const std::uint8_t* __restrict b2 = planes[2];
    for (int x = 0; x < w; ++x) c[x] = static_cast<std::uint32_t>(b0[x]) | static_cast<std::uint32_t>(b1[x]) << 8 | static_cast<std::uint32_t>(b2[x]) << 16;
  }
}

// ---- lanes: 16-bit vectors of the census matcher (lane = pixel) ---------------------------

#if defined(__AVX512BW__)
struct Lanes {
  using V = __m512i;
  using M = __mmask32;
  static constexpr int kLanes = 32;
  static V set1(std::uint16_t v) { return _mm512_set1_epi16(static_cast<short>(v)); }
  static V load(const std::uint16_t* p) { return _mm512_loadu_si512(p); }
  static void store(std::uint16_t* p, V v) { _mm512_storeu_si512(p, v); }
  static V add(V a, V b) { return _mm512_add_epi16(a, b); }
  static V sub(V a, V b) { return _mm512_sub_epi16(a, b); }
  static V min(V a, V b) { return _mm512_min_epu16(a, b); }
  static M not_less(V a, V b) { return _mm512_cmpge_epu16_mask(a, b); }
  static M not_equal(V a, V b) { return _mm512_cmpneq_epi16_mask(a, b); }
  // m ? min(a, b) : a
  static V min_where(M m, V a, V b) { return _mm512_mask_min_epu16(a, m, a, b); }
  static V select(M m, V if_true, V if_false) { return _mm512_mask_mov_epi16(if_false, m, if_true); }
  // Stores lanes m of v; the others must hold kNone already, and still do.
  static void store_lanes(std::uint16_t* p, M m, V v) { _mm512_mask_storeu_epi16(p, m, v); }
  static M all() { return static_cast<M>(~0u); }
  // Lanes [lo, hi) of a vector whose lane 0 is number `base`.
  static M range(int base, int lo, int hi) {
    const int a = std::clamp(lo - base, 0, 32), b = std::clamp(hi - base, 0, 32);
    const std::uint64_t upto_b = b >= 32 ? 0xffffffffull : ((1ull << b) - 1);
    const std::uint64_t upto_a = a >= 32 ? 0xffffffffull : ((1ull << a) - 1);
    return static_cast<M>(upto_b & ~upto_a);
  }
};
#elif defined(__AVX2__)
struct Lanes {
  using V = __m256i;
  using M = __m256i;
  static constexpr int kLanes = 16;
  static V set1(std::uint16_t v) { return _mm256_set1_epi16(static_cast<short>(v)); }
  static V load(const std::uint16_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
  static void store(std::uint16_t* p, V v) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v); }
  static V add(V a, V b) { return _mm256_add_epi16(a, b); }
  static V sub(V a, V b) { return _mm256_sub_epi16(a, b); }
  static V min(V a, V b) { return _mm256_min_epu16(a, b); }
  // Masks are vectors of all-ones / all-zero lanes.
  static M not_less(V a, V b) { return _mm256_cmpeq_epi16(_mm256_min_epu16(a, b), b); }  // a >= b
  static M not_equal(V a, V b) { return _mm256_xor_si256(_mm256_cmpeq_epi16(a, b), _mm256_set1_epi16(-1)); }
  static V min_where(M m, V a, V b) { return _mm256_blendv_epi8(a, _mm256_min_epu16(a, b), m); }
  static V select(M m, V if_true, V if_false) { return _mm256_blendv_epi8(if_false, if_true, m); }
  static void store_lanes(std::uint16_t* p, M m, V v) { store(p, select(m, v, set1(0xffff))); }
  static M all() { return _mm256_set1_epi16(-1); }
  static M range(int base, int lo, int hi) {
    const V iota = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    const V a = _mm256_set1_epi16(static_cast<short>(std::clamp(lo - base, -1, 16)));
    const V b = _mm256_set1_epi16(static_cast<short>(std::clamp(hi - base, -1, 16)));
    // a <= i < b  (signed)
    return _mm256_andnot_si256(_mm256_cmpgt_epi16(a, iota), _mm256_cmpgt_epi16(b, iota));
  }
};
#else
// One lane: the scalar reference path of the same algorithm.
struct Lanes {
  using V = std::uint16_t;
  using M = bool;
  static constexpr int kLanes = 1;
  static V set1(std::uint16_t v) { return v; }
  static V load(const std::uint16_t* p) { return *p; }
  static void store(std::uint16_t* p, V v) { *p = v; }
  static V add(V a, V b) { return static_cast<V>(a + b); }
  static V sub(V a, V b) { return static_cast<V>(a - b); }
  static V min(V a, V b) { return std::min(a, b); }
  static M not_less(V a, V b) { return a >= b; }
  static M not_equal(V a, V b) { return a != b; }
  static V min_where(M m, V a, V b) { return m ? std::min(a, b) : a; }
  static V select(M m, V if_true, V if_false) { return m ? if_true : if_false; }
  static M range(int base, int lo, int hi) { return base >= lo && base < hi; }
};
#endif

using V = Lanes::V;
using M = Lanes::M;
constexpr int L = Lanes::kLanes;

// ---- bytes: 8-bit vectors of the census matcher's raw costs (lane = pixel) -----------------
// Raw costs fit a byte (cost_cap <= 255), so they are computed kBytes pixels per operation
// (twice the 16-bit lanes: a 16-bit lane holds a pixel pair, census_band_pairs) and only the
// column sums are 16-bit. The scalar build has one byte and one 16-bit sum per pixel.

#if defined(__AVX512BW__)
struct Bytes {
  using B = __m512i;
  using K = __mmask64;
  static constexpr int kBytes = 64;
  static B load(const std::uint8_t* p) { return _mm512_loadu_si512(p); }
  static void store(std::uint8_t* p, B v) { _mm512_storeu_si512(p, v); }
  static B set1(std::uint8_t v) { return _mm512_set1_epi8(static_cast<char>(v)); }
  static B xor_(B a, B b) { return _mm512_xor_si512(a, b); }
  static B add(B a, B b) { return _mm512_add_epi8(a, b); }  // wraps
  static B sub(B a, B b) { return _mm512_sub_epi8(a, b); }  // wraps
  static B adds_u8(B a, B b) { return _mm512_adds_epu8(a, b); }
  static B min_u8(B a, B b) { return _mm512_min_epu8(a, b); }
  // |a - b| of unsigned bytes.
  static B absdiff_u8(B a, B b) { return _mm512_or_si512(_mm512_subs_epu8(a, b), _mm512_subs_epu8(b, a)); }
  // min(|a - b|, 128) of signed bytes (saturating subtraction, then the absolute value read
  // as unsigned: -128 -> 128).
  static B absdiff_i8_sat(B a, B b) { return _mm512_abs_epi8(_mm512_subs_epi8(a, b)); }
  static B popcount(B x) {
#if defined(__AVX512BITALG__)
    return _mm512_popcnt_epi8(x);
#else
    const B lut = _mm512_set4_epi32(0x04030302, 0x03020201, 0x03020201, 0x02010100);  // bytes 0 1 1 2 1 2 2 3 ...
    const B nib = _mm512_set1_epi8(0x0f);
    return _mm512_add_epi8(_mm512_shuffle_epi8(lut, _mm512_and_si512(x, nib)),
                           _mm512_shuffle_epi8(lut, _mm512_and_si512(_mm512_srli_epi16(x, 4), nib)));
#endif
  }
  // table[i] for i in [0, 64) (bytes of i above 63 are not used by the callers).
  struct Table {
    B t;
#if !defined(__AVX512VBMI__)
    B q[4];
#endif
    explicit Table(const std::uint8_t* table64) {
      t = _mm512_loadu_si512(table64);
#if !defined(__AVX512VBMI__)
      alignas(64) std::uint8_t rep[64];
      for (int k = 0; k < 4; ++k) {
        for (int j = 0; j < 64; ++j) rep[j] = table64[16 * k + (j & 15)];
        q[k] = _mm512_load_si512(rep);
      }
#endif
    }
  };
  static B lookup(const Table& tb, B i) {
#if defined(__AVX512VBMI__)
    return _mm512_permutexvar_epi8(i, tb.t);
#else
    const B lo = _mm512_mask_blend_epi8(_mm512_test_epi8_mask(i, _mm512_set1_epi8(16)), _mm512_shuffle_epi8(tb.q[0], i),
                                        _mm512_shuffle_epi8(tb.q[1], i));
    const B hi = _mm512_mask_blend_epi8(_mm512_test_epi8_mask(i, _mm512_set1_epi8(16)), _mm512_shuffle_epi8(tb.q[2], i),
                                        _mm512_shuffle_epi8(tb.q[3], i));
    return _mm512_mask_blend_epi8(_mm512_test_epi8_mask(i, _mm512_set1_epi8(32)), lo, hi);
#endif
  }
  static B select(K m, B if_true, B if_false) { return _mm512_mask_mov_epi8(if_false, m, if_true); }
  static K range(int base, int lo, int hi) {
    const int a = std::clamp(lo - base, 0, 64), b = std::clamp(hi - base, 0, 64);
    const std::uint64_t upto_b = b >= 64 ? ~0ull : ((1ull << b) - 1);
    const std::uint64_t upto_a = a >= 64 ? ~0ull : ((1ull << a) - 1);
    return upto_b & ~upto_a;
  }
  // Read as L 16-bit lanes, lane i holds bytes 2i and 2i + 1 (pixels x + 2i and x + 2i + 1):
  // their sum (unsigned or signed bytes; one vpmaddubsw) and the odd byte alone (one shift).
  static V pair_sum_u8(B v) { return _mm512_maddubs_epi16(v, _mm512_set1_epi8(1)); }
  static V pair_sum_i8(B v) { return _mm512_maddubs_epi16(_mm512_set1_epi8(1), v); }
  static V odd_u8(B v) { return _mm512_srli_epi16(v, 8); }
  static V odd_i8(B v) { return _mm512_srai_epi16(v, 8); }
};
#elif defined(__AVX2__)
struct Bytes {
  using B = __m256i;
  using K = __m256i;
  static constexpr int kBytes = 32;
  static B load(const std::uint8_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
  static void store(std::uint8_t* p, B v) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v); }
  static B set1(std::uint8_t v) { return _mm256_set1_epi8(static_cast<char>(v)); }
  static B xor_(B a, B b) { return _mm256_xor_si256(a, b); }
  static B add(B a, B b) { return _mm256_add_epi8(a, b); }
  static B sub(B a, B b) { return _mm256_sub_epi8(a, b); }
  static B adds_u8(B a, B b) { return _mm256_adds_epu8(a, b); }
  static B min_u8(B a, B b) { return _mm256_min_epu8(a, b); }
  static B absdiff_u8(B a, B b) { return _mm256_or_si256(_mm256_subs_epu8(a, b), _mm256_subs_epu8(b, a)); }
  static B absdiff_i8_sat(B a, B b) { return _mm256_abs_epi8(_mm256_subs_epi8(a, b)); }
  static B popcount(B x) {
    const B lut = _mm256_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2,
                                   3, 3, 4);
    const B nib = _mm256_set1_epi8(0x0f);
    return _mm256_add_epi8(_mm256_shuffle_epi8(lut, _mm256_and_si256(x, nib)),
                           _mm256_shuffle_epi8(lut, _mm256_and_si256(_mm256_srli_epi16(x, 4), nib)));
  }
  struct Table {
    B q[4];
    explicit Table(const std::uint8_t* table64) {
      for (int k = 0; k < 4; ++k) q[k] = _mm256_broadcastsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(table64 + 16 * k)));
    }
  };
  static B lookup(const Table& tb, B i) {
    const B b16 = _mm256_cmpeq_epi8(_mm256_and_si256(i, _mm256_set1_epi8(16)), _mm256_set1_epi8(16));
    const B b32 = _mm256_cmpeq_epi8(_mm256_and_si256(i, _mm256_set1_epi8(32)), _mm256_set1_epi8(32));
    const B idx = _mm256_and_si256(i, _mm256_set1_epi8(15));
    const B lo = _mm256_blendv_epi8(_mm256_shuffle_epi8(tb.q[0], idx), _mm256_shuffle_epi8(tb.q[1], idx), b16);
    const B hi = _mm256_blendv_epi8(_mm256_shuffle_epi8(tb.q[2], idx), _mm256_shuffle_epi8(tb.q[3], idx), b16);
    return _mm256_blendv_epi8(lo, hi, b32);
  }
  static B select(K m, B if_true, B if_false) { return _mm256_blendv_epi8(if_false, if_true, m); }
  static K range(int base, int lo, int hi) {
    const B iota = _mm256_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23,
                                    24, 25, 26, 27, 28, 29, 30, 31);
    const B a = _mm256_set1_epi8(static_cast<char>(std::clamp(lo - base, -1, 32)));
    const B b = _mm256_set1_epi8(static_cast<char>(std::clamp(hi - base, -1, 32)));
    return _mm256_andnot_si256(_mm256_cmpgt_epi8(a, iota), _mm256_cmpgt_epi8(b, iota));
  }
  static V pair_sum_u8(B v) { return _mm256_maddubs_epi16(v, _mm256_set1_epi8(1)); }
  static V pair_sum_i8(B v) { return _mm256_maddubs_epi16(_mm256_set1_epi8(1), v); }
  static V odd_u8(B v) { return _mm256_srli_epi16(v, 8); }
  static V odd_i8(B v) { return _mm256_srai_epi16(v, 8); }
};
#else
// One lane: the scalar build (kBytes == L == 1).
struct Bytes {
  using B = std::uint8_t;
  using K = bool;
  static constexpr int kBytes = 1;
  static B load(const std::uint8_t* p) { return *p; }
  static void store(std::uint8_t* p, B v) { *p = v; }
  static B set1(std::uint8_t v) { return v; }
  static B xor_(B a, B b) { return static_cast<B>(a ^ b); }
  static B add(B a, B b) { return static_cast<B>(a + b); }
  static B sub(B a, B b) { return static_cast<B>(a - b); }
  static B adds_u8(B a, B b) { return static_cast<B>(std::min(a + b, 255)); }
  static B min_u8(B a, B b) { return std::min(a, b); }
  static B absdiff_u8(B a, B b) { return static_cast<B>(a > b ? a - b : b - a); }
  static B absdiff_i8_sat(B a, B b) {
    const int d = std::clamp(static_cast<std::int8_t>(a) - static_cast<std::int8_t>(b), -128, 127);
    return static_cast<B>(std::abs(d));
  }
  static B popcount(B x) { return static_cast<B>(__builtin_popcount(x)); }
  struct Table {
    const std::uint8_t* t;
    explicit Table(const std::uint8_t* table64) : t(table64) {}
  };
  static B lookup(const Table& tb, B i) { return tb.t[i & 63]; }
  static B select(K m, B if_true, B if_false) { return m ? if_true : if_false; }
  static K range(int base, int lo, int hi) { return base >= lo && base < hi; }
};
#endif

constexpr int LB = Bytes::kBytes;

// ---- remap ---------------------------------------------------------------------------------

inline std::uint8_t remap_pixel(ConstGrayView src, int sx, int sy, int frac) {
  const int fx = frac & 31, fy = frac >> 5;
  auto px = [&](int x, int y) -> int {
    return (x >= 0 && y >= 0 && x < src.width && y < src.height) ? src.row(y)[x] : 0;
  };
  const int top = px(sx, sy) * 32 + (px(sx + 1, sy) - px(sx, sy)) * fx;
  const int bot = px(sx, sy + 1) * 32 + (px(sx + 1, sy + 1) - px(sx, sy + 1)) * fx;
  return static_cast<std::uint8_t>((top * 32 + (bot - top) * fy + 512) >> 10);
}

void remap_rows(const std::int16_t* xy, const std::uint16_t* frac, ConstGrayView src, GrayView dst, int y0, int y1) {
  const int w = dst.width;
  for (int y = y0; y < y1; ++y) {
    const std::int16_t* m = xy + 2 * static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    const std::uint16_t* f = frac + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    std::uint8_t* out = dst.row(y);
    int x = 0;
#if defined(__AVX512BW__)
    // 16 pixels per step: two 32-bit gathers fetch (p00 p01) and (p10 p11); pixels whose 2x2
    // neighbourhood (read as 4 bytes) is not inside the image go the scalar way.
    const __m512i max_x = _mm512_set1_epi32(src.width - 4), max_y = _mm512_set1_epi32(src.height - 2);
    const __m512i stride = _mm512_set1_epi32(static_cast<int>(src.stride));
    const __m512i lo16 = _mm512_set1_epi32(0xffff), byte = _mm512_set1_epi32(0xff);
    const auto* base = reinterpret_cast<const int*>(src.data);
    for (; x + 16 <= w; x += 16) {
      const __m512i pair = _mm512_loadu_si512(m + 2 * x);
      const __m512i sx = _mm512_srai_epi32(_mm512_slli_epi32(pair, 16), 16);
      const __m512i sy = _mm512_srai_epi32(pair, 16);
      const __mmask16 inside = _mm512_cmpge_epi32_mask(sx, _mm512_setzero_si512()) & _mm512_cmple_epi32_mask(sx, max_x) &
                               _mm512_cmpge_epi32_mask(sy, _mm512_setzero_si512()) & _mm512_cmple_epi32_mask(sy, max_y);
      if (inside != 0xffff) {
        for (int k = 0; k < 16; ++k) out[x + k] = remap_pixel(src, m[2 * (x + k)], m[2 * (x + k) + 1], f[x + k]);
        continue;
      }
      const __m512i off = _mm512_add_epi32(_mm512_mullo_epi32(sy, stride), sx);
      const __m512i g0 = _mm512_i32gather_epi32(off, base, 1);
      const __m512i g1 = _mm512_i32gather_epi32(_mm512_add_epi32(off, stride), base, 1);
      const __m512i fr = _mm512_cvtepu16_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(f + x)));
      const __m512i fx = _mm512_and_si512(fr, _mm512_set1_epi32(31)), fy = _mm512_srli_epi32(fr, 5);
      const __m512i p00 = _mm512_and_si512(g0, byte), p01 = _mm512_and_si512(_mm512_srli_epi32(g0, 8), byte);
      const __m512i p10 = _mm512_and_si512(g1, byte), p11 = _mm512_and_si512(_mm512_srli_epi32(g1, 8), byte);
      const __m512i top = _mm512_add_epi32(_mm512_slli_epi32(p00, 5), _mm512_mullo_epi32(_mm512_sub_epi32(p01, p00), fx));
      const __m512i bot = _mm512_add_epi32(_mm512_slli_epi32(p10, 5), _mm512_mullo_epi32(_mm512_sub_epi32(p11, p10), fx));
      __m512i v = _mm512_add_epi32(_mm512_slli_epi32(top, 5), _mm512_mullo_epi32(_mm512_sub_epi32(bot, top), fy));
      v = _mm512_srai_epi32(_mm512_add_epi32(v, _mm512_set1_epi32(512)), 10);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x), _mm512_cvtepi32_epi8(v));
      (void)lo16;
    }
#elif defined(__AVX2__)
    const __m256i max_x = _mm256_set1_epi32(src.width - 4), max_y = _mm256_set1_epi32(src.height - 2);
    const __m256i stride = _mm256_set1_epi32(static_cast<int>(src.stride));
    const __m256i byte = _mm256_set1_epi32(0xff), zero = _mm256_setzero_si256();
    const auto* base = reinterpret_cast<const int*>(src.data);
    for (; x + 8 <= w; x += 8) {
      const __m256i pair = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(m + 2 * x));
      const __m256i sx = _mm256_srai_epi32(_mm256_slli_epi32(pair, 16), 16);
      const __m256i sy = _mm256_srai_epi32(pair, 16);
      const __m256i outside = _mm256_or_si256(
          _mm256_or_si256(_mm256_cmpgt_epi32(sx, max_x), _mm256_cmpgt_epi32(zero, sx)),
          _mm256_or_si256(_mm256_cmpgt_epi32(sy, max_y), _mm256_cmpgt_epi32(zero, sy)));
      if (!_mm256_testz_si256(outside, outside)) {
        for (int k = 0; k < 8; ++k) out[x + k] = remap_pixel(src, m[2 * (x + k)], m[2 * (x + k) + 1], f[x + k]);
        continue;
      }
      const __m256i off = _mm256_add_epi32(_mm256_mullo_epi32(sy, stride), sx);
      const __m256i g0 = _mm256_i32gather_epi32(base, off, 1);
      const __m256i g1 = _mm256_i32gather_epi32(base, _mm256_add_epi32(off, stride), 1);
      const __m256i fr = _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(f + x)));
      const __m256i fx = _mm256_and_si256(fr, _mm256_set1_epi32(31)), fy = _mm256_srli_epi32(fr, 5);
      const __m256i p00 = _mm256_and_si256(g0, byte), p01 = _mm256_and_si256(_mm256_srli_epi32(g0, 8), byte);
      const __m256i p10 = _mm256_and_si256(g1, byte), p11 = _mm256_and_si256(_mm256_srli_epi32(g1, 8), byte);
      const __m256i top = _mm256_add_epi32(_mm256_slli_epi32(p00, 5), _mm256_mullo_epi32(_mm256_sub_epi32(p01, p00), fx));
      const __m256i bot = _mm256_add_epi32(_mm256_slli_epi32(p10, 5), _mm256_mullo_epi32(_mm256_sub_epi32(p11, p10), fx));
      __m256i v = _mm256_add_epi32(_mm256_slli_epi32(top, 5), _mm256_mullo_epi32(_mm256_sub_epi32(bot, top), fy));
      v = _mm256_srai_epi32(_mm256_add_epi32(v, _mm256_set1_epi32(512)), 10);
      const __m128i p16 = _mm_packus_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out + x), _mm_packus_epi16(p16, p16));
    }
#endif
    for (; x < w; ++x) out[x] = remap_pixel(src, m[2 * x], m[2 * x + 1], f[x]);
  }
}

// ---- census matcher ------------------------------------------------------------------------
//
// Layout: the lanes are pixels (x), the loops run over disparities. For one row and one
// disparity index p every stage is an element-wise operation on contiguous rows:
//   raw costs   left features at x, right features at x - d (plain rows, padded);
//   vertical    V[p][x] += raw(y + r) - raw(y - r - 1)    (8-bit ring of raw costs);
//   horizontal  H[x] = sum of V[p][x - r .. x + r]          (V rows padded with the edge);
//   left WTA    running min / index over p per x, plus what uniqueness and subpixel need
//               (the min over p <= i - 2 and >= i + 2, the costs at i - 1 and i + 1);
//   right WTA   running min / index over p per right pixel xr = x - d.
// Nothing needs a horizontal reduction within a vector, so the loops are throughput-bound.
// The scalar build runs this algorithm on one-lane vectors (census_band_impl); the SIMD builds
// keep the column sums per pixel pair instead (census_band_pairs, below), which computes the
// same sums with fewer operations: both are tested bit-exact against a plain reference.

constexpr std::uint16_t kNone = 0xffff;

// Rounded 128 * num / den for |num| <= den, den > 0 (half away from zero, like lround).
// A double division has twice the throughput of idiv; it is exact here: the quotient is a
// ratio of small integers, never within double rounding error of a .5 boundary it does not
// sit on exactly.
inline int round_ratio_128(int num, int den) {
  const double q = 128.0 * num / den;
  return static_cast<int>(q >= 0 ? q + 0.5 : q - 0.5);
}

inline std::size_t round_up(std::size_t v, std::size_t m) { return (v + m - 1) / m * m; }

// Byte planes of one feature row (census bytes 0..2, intensity, Sobel x and y as signed bytes)
// with `pad` entries on each side replicating the edge.
struct FeatureRows {
  std::uint8_t* plane[6];
  void load(const FeatureImage& f, int y, int pad) {
    const int w = f.width;
    const std::uint32_t* cs = f.census.data() + f.index(0, y);
    const std::int16_t* gx = f.gradient_x.data() + f.index(0, y);
    const std::int16_t* gy = f.gradient_y.data() + f.index(0, y);
    // One plane per loop, through restrict pointers: each loop vectorises.
    std::uint8_t* __restrict c0 = plane[0];
    std::uint8_t* __restrict c1 = plane[1];
    std::uint8_t* __restrict c2 = plane[2];
    std::uint8_t* __restrict px = plane[4];
    std::uint8_t* __restrict py = plane[5];
    for (int x = 0; x < w; ++x) c0[x] = static_cast<std::uint8_t>(cs[x]);
    for (int x = 0; x < w; ++x) c1[x] = static_cast<std::uint8_t>(cs[x] >> 8);
    for (int x = 0; x < w; ++x) c2[x] = static_cast<std::uint8_t>(cs[x] >> 16);
    std::memcpy(plane[3], f.intensity.data() + f.index(0, y), static_cast<std::size_t>(w));
    // Gradients are in [-128, 127] (features.hpp): the low byte is the signed byte.
    for (int x = 0; x < w; ++x) px[x] = static_cast<std::uint8_t>(gx[x]);
    for (int x = 0; x < w; ++x) py[x] = static_cast<std::uint8_t>(gy[x]);
    replicate_edges(w, pad);
  }
  // The same planes computed from the gray image (the features of row y, never stored whole).
  void compute(ConstGrayView gray, int y, int pad, std::uint8_t* scratch) {
    std::uint8_t* const census[3] = {plane[0], plane[1], plane[2]};
    feature_row<std::uint8_t>(gray, y, scratch, plane[3], plane[4], plane[5], census);
    replicate_edges(gray.width, pad);
  }
  void replicate_edges(int w, int pad) {
    for (auto* p : plane) {
      std::memset(p - pad, p[0], static_cast<std::size_t>(pad));
      std::memset(p + w, p[w - 1], static_cast<std::size_t>(pad));
    }
  }
};

// The feature rows of image row y of both images, loaded or computed (CensusBandArgs).
inline void feature_rows_of(const CensusBandArgs& a, int y, int pad, FeatureRows& left, FeatureRows& right,
                            CensusWorkspace& ws) {
  if (a.left) {
    left.load(*a.left, y, pad);
    right.load(*a.right, y, pad);
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::uint8_t* scratch = ws.gray_rows.reserve(5 * static_cast<std::size_t>(a.left_gray.width + 4));
  left.compute(a.left_gray, y, pad, scratch);
  right.compute(a.right_gray, y, pad, scratch);
  ws.feature_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The weighted terms of the cost as 64-entry byte tables (index: the capped raw term).
struct CostTables {
  alignas(64) std::uint8_t census[64];
  alignas(64) std::uint8_t intensity[64];
  alignas(64) std::uint8_t gradient[64];
  explicit CostTables(const CensusCost& c) {
    for (int k = 0; k < 64; ++k) {
      census[k] = static_cast<std::uint8_t>(c.census_weight * std::min(k, 24));
      intensity[k] = static_cast<std::uint8_t>(c.intensity_weight * std::min(k, c.intensity_cap));
      gradient[k] = static_cast<std::uint8_t>(c.gradient_weight * std::min(k, c.gradient_cap));
    }
  }
};

struct CostWeights {
  Bytes::Table census, intensity, gradient;
  Bytes::B cap, c63, gradient_cap;
  explicit CostWeights(const CostTables& t, std::uint8_t cost_cap, std::uint8_t g_cap)
      : census(t.census),
        intensity(t.intensity),
        gradient(t.gradient),
        cap(Bytes::set1(cost_cap)),
        c63(Bytes::set1(63)),
        gradient_cap(Bytes::set1(g_cap)) {}
};

// Raw costs of one row at disparity d (left pixel x, right pixel x - d) for x in [0, xend),
// LB pixels per step, as bytes:
//   c = T_census[hamming] + T_intensity[min(|dI|, 63)] + T_gradient[min(|dGx| + |dGy|, 63)]
// (the tables hold weight * min(term, cap) with caps <= 63, so this is the documented cost;
// cost_cap <= 255, so nothing wraps). Init: vr[x] += c, ring[x] = c; otherwise
// vr[x] += c - ring[x], ring[x] = c, the difference taken in signed bytes when the cost cap
// is at most 127 (Small, the SIMD builds) and in 16 bits otherwise.
// Direct: the default weights (census 2, gradient 1, no intensity term): 2 x hamming (<= 24, so
// the table's min is void) as an addition and min(|dGx| + |dGy|, cap) without the tables, two
// table lookups (shuffles) fewer per vector; the same values as the tables give.
// The SIMD builds keep the column sums per pixel pair (census_band_pairs): vr is the row of
// pair sums P, odd the row of odd columns O; the scalar build one per pixel in vr (odd unused).
template <bool Init, bool Small, bool UseI, bool UseG, bool Direct = false>
void cost_row(const FeatureRows& lf, const FeatureRows& rf, int d, int w, int xend, const CostWeights& k,
              std::uint8_t* __restrict ring, std::uint16_t* __restrict vr, std::uint16_t* __restrict odd = nullptr) {
  using Bt = Bytes;
  const std::uint8_t* __restrict l0 = lf.plane[0];
  const std::uint8_t* __restrict l1 = lf.plane[1];
  const std::uint8_t* __restrict l2 = lf.plane[2];
  const std::uint8_t* __restrict l3 = lf.plane[3];
  const std::uint8_t* __restrict l4 = lf.plane[4];
  const std::uint8_t* __restrict l5 = lf.plane[5];
  const std::uint8_t* __restrict r0 = rf.plane[0] - d;
  const std::uint8_t* __restrict r1 = rf.plane[1] - d;
  const std::uint8_t* __restrict r2 = rf.plane[2] - d;
  const std::uint8_t* __restrict r3 = rf.plane[3] - d;
  const std::uint8_t* __restrict r4 = rf.plane[4] - d;
  const std::uint8_t* __restrict r5 = rf.plane[5] - d;
  auto one = [&](int x) {
    const Bt::B h = Bt::add(Bt::add(Bt::popcount(Bt::xor_(Bt::load(l0 + x), Bt::load(r0 + x))),
                                    Bt::popcount(Bt::xor_(Bt::load(l1 + x), Bt::load(r1 + x)))),
                            Bt::popcount(Bt::xor_(Bt::load(l2 + x), Bt::load(r2 + x))));
    if constexpr (Direct) {
      const Bt::B dg = Bt::min_u8(Bt::adds_u8(Bt::absdiff_i8_sat(Bt::load(l4 + x), Bt::load(r4 + x)),
                                              Bt::absdiff_i8_sat(Bt::load(l5 + x), Bt::load(r5 + x))),
                                  k.gradient_cap);
      return Bt::add(Bt::add(h, h), dg);
    }
    Bt::B cost = Bt::lookup(k.census, h);
    if constexpr (UseI) {
      const Bt::B di = Bt::min_u8(Bt::absdiff_u8(Bt::load(l3 + x), Bt::load(r3 + x)), k.c63);
      cost = Bt::add(cost, Bt::lookup(k.intensity, di));
    }
    if constexpr (UseG) {
      const Bt::B dg = Bt::min_u8(Bt::adds_u8(Bt::absdiff_i8_sat(Bt::load(l4 + x), Bt::load(r4 + x)),
                                              Bt::absdiff_i8_sat(Bt::load(l5 + x), Bt::load(r5 + x))),
                                  k.c63);
      cost = Bt::add(cost, Bt::lookup(k.gradient, dg));
    }
    return cost;
  };
  auto put = [&](int x, Bt::B cost) {
#if defined(__AVX2__)
    // Lane k of P and O: pixels x + 2k (low byte) and x + 2k + 1 (high byte).
    std::uint16_t* pk = vr + x / 2;
    std::uint16_t* ok = odd + x / 2;
    if constexpr (Init) {
      Bt::store(ring + x, cost);
      Lanes::store(pk, Lanes::add(Lanes::load(pk), Bt::pair_sum_u8(cost)));
      Lanes::store(ok, Lanes::add(Lanes::load(ok), Bt::odd_u8(cost)));
    } else {
      const Bt::B old = Bt::load(ring + x);
      Bt::store(ring + x, cost);
      if constexpr (Small) {
        const Bt::B delta = Bt::sub(cost, old);
        Lanes::store(pk, Lanes::add(Lanes::load(pk), Bt::pair_sum_i8(delta)));
        Lanes::store(ok, Lanes::add(Lanes::load(ok), Bt::odd_i8(delta)));
      } else {
        Lanes::store(pk, Lanes::add(Lanes::sub(Lanes::load(pk), Bt::pair_sum_u8(old)), Bt::pair_sum_u8(cost)));
        Lanes::store(ok, Lanes::add(Lanes::sub(Lanes::load(ok), Bt::odd_u8(old)), Bt::odd_u8(cost)));
      }
    }
#else
    (void)odd;
    if constexpr (Init) {
      Bt::store(ring + x, cost);
      vr[x] = static_cast<V>(vr[x] + cost);
    } else {
      const Bt::B old = Bt::load(ring + x);
      Bt::store(ring + x, cost);
      vr[x] = static_cast<V>(vr[x] + cost - old);  // 16-bit wrap-around: the exact sum
    }
#endif
  };
  // Vectors with right pixels outside [0, w) take the cap there: x < d + LB (left border) and
  // x + LB > w + d (right border, only where d < 0 or the padding lanes).
  const int inner_lo = std::min(xend, std::max(0, (d + LB - 1) / LB * LB));
  int x = 0;
  for (; x < inner_lo; x += LB) put(x, Bt::select(Bt::range(x - d, 0, w), one(x), k.cap));
  const int inner_hi = std::max(inner_lo, (w + d) / LB * LB);
  for (; x < std::min(inner_hi, xend); x += LB) put(x, one(x));
  for (; x < xend; x += LB) put(x, Bt::select(Bt::range(x - d, 0, w), one(x), k.cap));
}

template <bool Init>
void cost_row_any(bool small, bool use_i, bool use_g, bool direct, const FeatureRows& lf, const FeatureRows& rf, int d, int w,
                  int xend, const CostWeights& k, std::uint8_t* ring, std::uint16_t* vr, std::uint16_t* odd = nullptr) {
  auto go = [&](auto s) {
    constexpr bool S = decltype(s)::value;
    if (direct) cost_row<Init, S, false, true, true>(lf, rf, d, w, xend, k, ring, vr, odd);
    else if (use_i && use_g) cost_row<Init, S, true, true, false>(lf, rf, d, w, xend, k, ring, vr, odd);
    else if (use_i) cost_row<Init, S, true, false, false>(lf, rf, d, w, xend, k, ring, vr, odd);
    else if (use_g) cost_row<Init, S, false, true, false>(lf, rf, d, w, xend, k, ring, vr, odd);
    else cost_row<Init, S, false, false, false>(lf, rf, d, w, xend, k, ring, vr, odd);
  };
  if (small) go(std::true_type{});
  else go(std::false_type{});
}

// The per-pixel results of the winner-take-alls of one row.
struct RowResult {
  const std::uint16_t* best;   // smallest aggregated cost
  const std::uint16_t* index;  // its disparity index p (smallest p on ties)
  const std::uint16_t* other;  // smallest cost over |p' - p| > 1, kNone if none
  const std::uint16_t* below;  // cost at p - 1
  const std::uint16_t* above;  // cost at p + 1
  const std::int16_t* right;   // right->left disparity, -1 = none
};

// Uniqueness, LR check, subpixel and output of pixels [x0, w) (the reference path).
inline void finish_pixels(const RowResult& q, int x0, int w, int D, int mind, int u, int lr, bool subpixel,
                          std::uint16_t* out) {
  for (int x = x0; x < w; ++x) {
    const int bp = q.index[x];
    const int best = q.best[x];
    bool ok = true;
    if (u > 0 && q.other[x] != kNone) ok = static_cast<long long>(q.other[x]) * (100 - u) >= static_cast<long long>(best) * 100;
    const int dd = mind + bp;
    const int xr = x - dd;
    ok = ok && xr >= 0 && xr < w;
    if (ok && lr >= 0) ok = q.right[xr] >= 0 && std::abs(q.right[xr] - dd) <= lr;
    std::uint16_t o = 0;
    if (ok) {
      int value = dd * 256;
      if (subpixel && bp > 0 && bp < D - 1) {
        const int cl = q.below[x], cr = q.above[x];
        const int denom = cl + cr - 2 * best;
        if (denom > 0) value += round_ratio_128(cl - cr, denom);
      }
      if (value > 0) o = static_cast<std::uint16_t>(std::min(value, 65535));
    }
    out[x] = o;
  }
}

#if defined(__AVX512BW__)
// Rounded 128 * num / den of 8 lanes, as round_ratio_128 (the same double arithmetic).
inline __m256i round_ratio_128_x8(__m256i num, __m256i den, __mmask8 m) {
  const __m512d q = _mm512_maskz_div_pd(m, _mm512_mul_pd(_mm512_set1_pd(128.0), _mm512_cvtepi32_pd(num)), _mm512_cvtepi32_pd(den));
  const __mmask8 neg = _mm512_cmp_pd_mask(q, _mm512_setzero_pd(), _CMP_LT_OQ);
  const __m512d h = _mm512_mask_blend_pd(neg, _mm512_set1_pd(0.5), _mm512_set1_pd(-0.5));
  return _mm512_cvttpd_epi32(_mm512_add_pd(q, h));
}

void finish_row(const RowResult& q, int w, int D, int mind, int u, int lr, bool subpixel, std::uint16_t* out) {
  const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i vmind = _mm512_set1_epi32(mind), vw = _mm512_set1_epi32(w), zero = _mm512_setzero_si512();
  const __m512i vnone = _mm512_set1_epi32(kNone), vu = _mm512_set1_epi32(100 - u), v100 = _mm512_set1_epi32(100);
  const __m512i vlr = _mm512_set1_epi32(lr), vdm1 = _mm512_set1_epi32(D - 1), vmax = _mm512_set1_epi32(65535);
  auto ld = [](const std::uint16_t* p) { return _mm512_cvtepu16_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p))); };
  int x = 0;
  for (; x + 16 <= w; x += 16) {
    const __m512i bp = ld(q.index + x), best = ld(q.best + x);
    __mmask16 ok = 0xffff;
    if (u > 0) {
      const __m512i o = ld(q.other + x);
      ok = static_cast<__mmask16>(_mm512_cmpeq_epi32_mask(o, vnone) |
                                  _mm512_cmpge_epi32_mask(_mm512_mullo_epi32(o, vu), _mm512_mullo_epi32(best, v100)));
    }
    const __m512i dd = _mm512_add_epi32(bp, vmind);
    const __m512i xr = _mm512_sub_epi32(_mm512_add_epi32(iota, _mm512_set1_epi32(x)), dd);
    ok = static_cast<__mmask16>(ok & _mm512_cmpge_epi32_mask(xr, zero) & _mm512_cmplt_epi32_mask(xr, vw));
    if (lr >= 0) {
      __m512i rd = _mm512_mask_i32gather_epi32(zero, ok, xr, q.right, 2);
      rd = _mm512_srai_epi32(_mm512_slli_epi32(rd, 16), 16);
      ok = static_cast<__mmask16>(ok & _mm512_cmpge_epi32_mask(rd, zero) &
                                  _mm512_cmple_epi32_mask(_mm512_abs_epi32(_mm512_sub_epi32(rd, dd)), vlr));
    }
    __m512i value = _mm512_slli_epi32(dd, 8);
    if (subpixel) {
      const __m512i cl = ld(q.below + x), cr = ld(q.above + x);
      const __m512i den = _mm512_sub_epi32(_mm512_add_epi32(cl, cr), _mm512_add_epi32(best, best));
      const __mmask16 sp = static_cast<__mmask16>(ok & _mm512_cmpgt_epi32_mask(bp, zero) & _mm512_cmplt_epi32_mask(bp, vdm1) &
                                                  _mm512_cmpgt_epi32_mask(den, zero));
      if (sp) {
        const __m512i num = _mm512_sub_epi32(cl, cr);
        const __m256i lo = round_ratio_128_x8(_mm512_castsi512_si256(num), _mm512_castsi512_si256(den), static_cast<__mmask8>(sp));
        const __m256i hi = round_ratio_128_x8(_mm512_extracti64x4_epi64(num, 1), _mm512_extracti64x4_epi64(den, 1),
                                              static_cast<__mmask8>(sp >> 8));
        value = _mm512_mask_add_epi32(value, sp, value, _mm512_inserti64x4(_mm512_castsi256_si512(lo), hi, 1));
      }
    }
    ok = static_cast<__mmask16>(ok & _mm512_cmpgt_epi32_mask(value, zero));
    const __m512i o = _mm512_maskz_min_epi32(ok, value, vmax);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + x), _mm512_cvtepi32_epi16(o));
  }
  finish_pixels(q, x, w, D, mind, u, lr, subpixel, out);
}
#elif defined(__AVX2__)
inline __m128i round_ratio_128_x4(__m128i num, __m128i den, __m128i m) {
  const __m256d m64 = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(m));
  const __m256d dn = _mm256_blendv_pd(_mm256_set1_pd(1.0), _mm256_cvtepi32_pd(den), m64);
  const __m256d q = _mm256_div_pd(_mm256_mul_pd(_mm256_set1_pd(128.0), _mm256_cvtepi32_pd(num)), dn);
  const __m256d neg = _mm256_cmp_pd(q, _mm256_setzero_pd(), _CMP_LT_OQ);
  const __m256d h = _mm256_blendv_pd(_mm256_set1_pd(0.5), _mm256_set1_pd(-0.5), neg);
  return _mm256_cvttpd_epi32(_mm256_add_pd(q, h));
}

void finish_row(const RowResult& q, int w, int D, int mind, int u, int lr, bool subpixel, std::uint16_t* out) {
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i vmind = _mm256_set1_epi32(mind), vw = _mm256_set1_epi32(w), zero = _mm256_setzero_si256();
  const __m256i vnone = _mm256_set1_epi32(kNone), vu = _mm256_set1_epi32(100 - u), v100 = _mm256_set1_epi32(100);
  const __m256i vlr = _mm256_set1_epi32(lr), vdm1 = _mm256_set1_epi32(D - 1), minus1 = _mm256_set1_epi32(-1);
  auto ld = [](const std::uint16_t* p) { return _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p))); };
  int x = 0;
  for (; x + 8 <= w; x += 8) {
    const __m256i bp = ld(q.index + x), best = ld(q.best + x);
    __m256i ok = minus1;
    if (u > 0) {
      const __m256i o = ld(q.other + x);
      // o * (100 - u) >= best * 100
      ok = _mm256_or_si256(_mm256_cmpeq_epi32(o, vnone),
                           _mm256_xor_si256(_mm256_cmpgt_epi32(_mm256_mullo_epi32(best, v100), _mm256_mullo_epi32(o, vu)), minus1));
    }
    const __m256i dd = _mm256_add_epi32(bp, vmind);
    const __m256i xr = _mm256_sub_epi32(_mm256_add_epi32(iota, _mm256_set1_epi32(x)), dd);
    ok = _mm256_and_si256(ok, _mm256_andnot_si256(_mm256_cmpgt_epi32(zero, xr), _mm256_cmpgt_epi32(vw, xr)));
    if (lr >= 0) {
      __m256i rd = _mm256_mask_i32gather_epi32(zero, reinterpret_cast<const int*>(q.right), xr, ok, 2);
      rd = _mm256_srai_epi32(_mm256_slli_epi32(rd, 16), 16);
      const __m256i good = _mm256_andnot_si256(_mm256_cmpgt_epi32(zero, rd),
                                               _mm256_xor_si256(_mm256_cmpgt_epi32(_mm256_abs_epi32(_mm256_sub_epi32(rd, dd)), vlr), minus1));
      ok = _mm256_and_si256(ok, good);
    }
    __m256i value = _mm256_slli_epi32(dd, 8);
    if (subpixel) {
      const __m256i cl = ld(q.below + x), cr = ld(q.above + x);
      const __m256i den = _mm256_sub_epi32(_mm256_add_epi32(cl, cr), _mm256_add_epi32(best, best));
      const __m256i sp = _mm256_and_si256(_mm256_and_si256(ok, _mm256_cmpgt_epi32(bp, zero)),
                                          _mm256_and_si256(_mm256_cmpgt_epi32(vdm1, bp), _mm256_cmpgt_epi32(den, zero)));
      if (!_mm256_testz_si256(sp, sp)) {
        const __m256i num = _mm256_sub_epi32(cl, cr);
        const __m128i lo = round_ratio_128_x4(_mm256_castsi256_si128(num), _mm256_castsi256_si128(den), _mm256_castsi256_si128(sp));
        const __m128i hi = round_ratio_128_x4(_mm256_extracti128_si256(num, 1), _mm256_extracti128_si256(den, 1),
                                              _mm256_extracti128_si256(sp, 1));
        value = _mm256_add_epi32(value, _mm256_and_si256(sp, _mm256_set_m128i(hi, lo)));
      }
    }
    ok = _mm256_and_si256(ok, _mm256_cmpgt_epi32(value, zero));
    const __m256i o = _mm256_and_si256(ok, value);  // packus saturates to 65535
    const __m256i packed = _mm256_permute4x64_epi64(_mm256_packus_epi32(o, o), 0x08);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x), _mm256_castsi256_si128(packed));
  }
  finish_pixels(q, x, w, D, mind, u, lr, subpixel, out);
}
#else
void finish_row(const RowResult& q, int w, int D, int mind, int u, int lr, bool subpixel, std::uint16_t* out) {
  finish_pixels(q, 0, w, D, mind, u, lr, subpixel, out);
}
#endif

// Disparities handled per pass of the left winner-take-all (its state stays in registers).
constexpr int kGroup = 8;

// The left winner-take-all of one lane vector, its state in registers across a group.
// The masks say "not a new best" (one compare, and the selects take their operands swapped):
// i1 <= p - 1 always, so "p >= i1 + 2" is "not p == i1 + 1", and p == i1 + 1 is "the previous
// disparity was a new best".
struct WtaState {
  V b, i, s, q, e0, e2, hp;  // best, index, s2, pm2, c0, c2 (RowResult) and H[p - 1]
  M far;                      // p != i1 + 1
  WtaState(const std::uint16_t* b1, const std::uint16_t* i1, const std::uint16_t* s2, const std::uint16_t* pm2,
           const std::uint16_t* c0, const std::uint16_t* c2, const std::uint16_t* h_prev, int x, V p0_minus_1)
      : b(Lanes::load(b1 + x)),
        i(Lanes::load(i1 + x)),
        s(Lanes::load(s2 + x)),
        q(Lanes::load(pm2 + x)),
        e0(Lanes::load(c0 + x)),
        e2(Lanes::load(c2 + x)),
        hp(Lanes::load(h_prev + x)),
        far(Lanes::not_equal(i, p0_minus_1)) {}
  // The aggregated cost hv of disparity index p.
  void step(V hv, V p) {
    const M kept = Lanes::not_less(hv, b);  // not a new best
    s = Lanes::min_where(far, s, hv);
    s = Lanes::select(kept, s, q);
    e2 = Lanes::select(far, e2, hv);
    e0 = Lanes::select(kept, e0, hp);
    q = b;
    b = Lanes::min(b, hv);
    i = Lanes::select(kept, i, p);
    hp = hv;
    far = kept;
  }
  void store(std::uint16_t* b1, std::uint16_t* i1, std::uint16_t* s2, std::uint16_t* pm2, std::uint16_t* c0,
             std::uint16_t* c2, int x) const {
    Lanes::store(b1 + x, b);
    Lanes::store(i1 + x, i);
    Lanes::store(s2 + x, s);
    Lanes::store(pm2 + x, q);
    Lanes::store(c0 + x, e0);
    Lanes::store(c2 + x, e2);
  }
};

#if !defined(__AVX2__)
// Band of rows [y0, y1), one pixel per lane (the scalar build: the reference path the SIMD
// builds' census_band_pairs is tested against). See census_matcher.hpp for the definitions.
// R is the window radius when known at compile time, 0 to take it at run time.
template <int R>
void census_band_impl(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws) {
  const int w = a.width(), h = a.height();
  const int D = a.num_disparities, mind = a.min_disparity;
  const int r = R > 0 ? R : a.window_size / 2, win = 2 * r + 1;
  const CensusCost& cc = a.cost;
  const std::uint16_t cap = static_cast<std::uint16_t>(cc.cost_cap());
  const int slots = win;  // rows y - r - 1 and y + r share a slot

  const std::size_t wpad = round_up(static_cast<std::size_t>(w), static_cast<std::size_t>(LB));  // LB >= L
  // V rows: [vl pad | wpad | vr pad], pads at least r (edge replicas) plus a vector of slack.
  const std::size_t vl = round_up(static_cast<std::size_t>(r), 32) + 64;
  const std::size_t vstride = vl + wpad + round_up(static_cast<std::size_t>(r) + 32, 32) + 64;
  // Feature rows: right pixels x - d for x in [0, wpad), d in [mind, mind + D).
  const std::size_t fpad = round_up(static_cast<std::size_t>(std::abs(mind) + D) + 128, 64);
  const std::size_t fstride = fpad + wpad + fpad;
  // Right WTA state, indexed by xr + roff.
  const std::size_t roff = fpad;
  const std::size_t rstride = roff + wpad + fpad;

  std::uint8_t* ring = ws.ring.reserve(static_cast<std::size_t>(slots) * static_cast<std::size_t>(D) * wpad + 64);
  std::uint16_t* vert = ws.vertical.reserve(static_cast<std::size_t>(D) * vstride + 64);
  std::uint8_t* frow = ws.right_rows.reserve(fstride * 12 + 64);
  // Left WTA state (6 rows), kGroup + 1 H rows, right WTA state (2 rows).
  // H rows of one group, padded with kNone (the right WTA reads them shifted by up to L + kGroup).
  const std::size_t hpad = 64;
  const std::size_t hstride = hpad + wpad + hpad;
  std::uint16_t* st = ws.lane_scratch.reserve(wpad * 6 + hstride * kGroup + rstride * 2 + 64);
  std::int16_t* right_disp = ws.right_disparity.reserve(static_cast<std::size_t>(w) + 64);

  FeatureRows left_rows, right_rows;
  for (int k = 0; k < 6; ++k) {
    left_rows.plane[k] = frow + static_cast<std::size_t>(k) * fstride + fpad;
    right_rows.plane[k] = frow + static_cast<std::size_t>(6 + k) * fstride + fpad;
  }
  std::uint16_t* b1 = st;             // best cost so far
  std::uint16_t* i1 = st + wpad;      // its index p
  std::uint16_t* s2 = st + 2 * wpad;  // min cost over p with |p - i1| > 1
  std::uint16_t* pm2 = st + 3 * wpad; // min cost over p' <= p - 2
  std::uint16_t* c0 = st + 4 * wpad;  // cost at i1 - 1
  std::uint16_t* c2 = st + 5 * wpad;  // cost at i1 + 1
  // H of the group's disparities, row j at hb + j * hstride; the last row holds the previous
  // group's last H until it is overwritten.
  std::uint16_t* hb = st + 6 * wpad + hpad;
  std::fill(hb - hpad, hb - hpad + hstride * kGroup, kNone);
  std::uint16_t* rbest = st + 6 * wpad + hstride * kGroup + roff;
  std::uint16_t* ridx = rbest + rstride;

  const CostTables tables(cc);
  const CostWeights kw(tables, static_cast<std::uint8_t>(cap), static_cast<std::uint8_t>(cc.gradient_cap));
  const bool small = cap <= 127;
  const bool use_i = cc.intensity_weight != 0, use_g = cc.gradient_weight != 0;
  const bool direct = cc.census_weight == 2 && !use_i && cc.gradient_weight == 1;  // the default weights

  auto slot_of = [&](int v) {
    return ring + static_cast<std::size_t>((v - (y0 - r)) % slots) * static_cast<std::size_t>(D) * wpad;
  };
  auto clamp_row = [&](int v) { return std::clamp(v, 0, h - 1); };
  auto vrow = [&](int p) { return vert + static_cast<std::size_t>(p) * vstride + vl; };
  const int xend = static_cast<int>(wpad);

  // Vertical sums for the first row of the band.
  std::fill(vert, vert + static_cast<std::size_t>(D) * vstride, std::uint16_t{0});
  for (int v = y0 - r; v <= y0 + r; ++v) {
    std::uint8_t* s = slot_of(v);
    const int yy = clamp_row(v);
    feature_rows_of(a, yy, static_cast<int>(fpad), left_rows, right_rows, ws);
    for (int p = 0; p < D; ++p) {
      cost_row_any<true>(small, use_i, use_g, direct, left_rows, right_rows, mind + p, w, xend, kw,
                         s + static_cast<std::size_t>(p) * wpad, vrow(p));
    }
  }

  const V v_none = Lanes::set1(kNone);
  for (int y = y0; y < y1; ++y) {
    std::uint8_t* s_ring = nullptr;
    if (y > y0) {
      s_ring = slot_of(y + r);
      const int yy = clamp_row(y + r);
      feature_rows_of(a, yy, static_cast<int>(fpad), left_rows, right_rows, ws);
    }
    for (int x = 0; x < xend; x += L) {
      Lanes::store(b1 + x, v_none);
      Lanes::store(pm2 + x, v_none);
      Lanes::store(s2 + x, v_none);
      Lanes::store(i1 + x, Lanes::set1(0));
    }
    std::fill(rbest - roff, rbest - roff + rstride, kNone);
    std::fill(ridx - roff, ridx - roff + rstride, kNone);

    for (int p0 = 0; p0 < D; p0 += kGroup) {
      // Vertical sums of the group's disparities for row y: add row y + r, drop row y - r - 1.
      for (int j = 0; j < kGroup; ++j) {
        const int p = p0 + j;
        std::uint16_t* vr = vrow(p);
        if (s_ring) {
          cost_row_any<false>(small, use_i, use_g, direct, left_rows, right_rows, mind + p, w, xend, kw,
                              s_ring + static_cast<std::size_t>(p) * wpad, vr);
        }
        // Edge replicas for the horizontal window.
        for (int k = 1; k <= r; ++k) {
          vr[-k] = vr[0];
          vr[w - 1 + k] = vr[w - 1];
        }
      }
      // Horizontal sums and the left WTA, the state in registers across the group.
      V vp[kGroup + 1];  // vp[j] = p0 + j - 1
      for (int j = 0; j <= kGroup; ++j) vp[j] = Lanes::set1(static_cast<std::uint16_t>(p0 + j - 1));
      const std::uint16_t* const v0 = vrow(p0);
      for (int x = 0; x < xend; x += L) {
        WtaState left(b1, i1, s2, pm2, c0, c2, hb + (kGroup - 1) * hstride, x, vp[0]);
#pragma GCC unroll 8
        for (int j = 0; j < kGroup; ++j) {
          const std::uint16_t* vr = v0 + j * vstride + x;
          V hv = Lanes::load(vr - r);
#pragma GCC unroll 32
          for (int k = 1 - r; k <= r; ++k) hv = Lanes::add(hv, Lanes::load(vr + k));
          left.step(hv, vp[j + 1]);
          // Lanes beyond the image never win the right WTA.
          Lanes::store(hb + j * hstride + x, x + L > w ? Lanes::select(Lanes::range(x, 0, w), hv, v_none) : hv);
        }
        left.store(b1, i1, s2, pm2, c0, c2, x);
      }
      // Right WTA: right pixel xr gets H_j[xr + d0 + j]; p ascending and strict < keep the
      // smallest d.
      {
        const int d0 = mind + p0;
        const int xr_begin = -((d0 + kGroup - 1 + L - 1) / L) * L;
        const int xr_end = xend - d0;
        for (int xr = xr_begin; xr < xr_end; xr += L) {
          V rb = Lanes::load(rbest + xr), ri = Lanes::load(ridx + xr);
#pragma GCC unroll 8
          for (int j = 0; j < kGroup; ++j) {
            const V hv = Lanes::load(hb + j * hstride + xr + d0 + j);
            const M kept = Lanes::not_less(hv, rb);
            rb = Lanes::min(rb, hv);
            ri = Lanes::select(kept, ri, vp[j + 1]);
          }
          Lanes::store(rbest + xr, rb);
          Lanes::store(ridx + xr, ri);
        }
      }
    }
    for (int x = 0; x < w; ++x) right_disp[x] = ridx[x] == kNone ? std::int16_t{-1} : static_cast<std::int16_t>(mind + ridx[x]);

    // Uniqueness, subpixel, LR check and output.
    RowResult res{b1, i1, s2, c0, c2, right_disp};
    finish_row(res, w, D, mind, a.uniqueness_ratio, a.lr_tolerance, a.subpixel, a.out.row(y));
    if (!a.right_out.empty()) std::memcpy(a.right_out.row(y), right_disp, static_cast<std::size_t>(w) * sizeof(std::int16_t));
  }
}

#else
// ---- census matcher in pixel pairs (the SIMD builds) ---------------------------------------
//
// A byte vector of raw costs holds LB = 2L pixels; read as L 16-bit lanes, lane k holds its
// pixels 2k (low byte) and 2k + 1 (high byte). So the column sums are kept per pixel pair:
//   P[k] = V[2k] + V[2k + 1]   (the bytes' pairs summed: one vpmaddubsw, no lane crossing)
//   O[k] = V[2k + 1]           (the odd bytes: one shift)
// (E[k] = V[2k] = P[k] - O[k]), and the window sums of even and odd pixels take a few P and O
// rows shifted by whole lanes:
//   r = 2m + 1:  H(2k) = T + O[k - m - 1],  H(2k + 1) = T + P[k + m + 1] - O[k + m + 1],
//                T = P[k - m] + ... + P[k + m]
//   r = 2m:      H(2k + 1) = U + O[k - m],  H(2k) = U + P[k - m] - O[k + m],
//                U = P[k - m + 1] + ... + P[k + m]
// For a 9 window that is 6 additions per 2L pixels and disparity; per-pixel column sums took
// 3 shuffles to widen the bytes, then a pass of 3-column sums (8 shuffles, 4 additions) and 4
// more additions. Both winner-take-alls run on the even and the odd pixels as two lane vectors
// (every state row has an even and an odd half); the results are interleaved once per row.
// The algorithm and the results are those of census_band_impl (the scalar build runs that).

// Window sums of the even pixels (he) and the odd pixels (ho) of the pairs at pp / po.
template <int R>
inline void pair_window(const std::uint16_t* pp, const std::uint16_t* po, int r, V& he, V& ho) {
  const int rr = R > 0 ? R : r;
  const int m = rr / 2;
  if (rr % 2 == 1) {
    V t = Lanes::load(pp - m);
#pragma GCC unroll 16
    for (int i = 1 - m; i <= m; ++i) t = Lanes::add(t, Lanes::load(pp + i));
    he = Lanes::add(t, Lanes::load(po - m - 1));
    ho = Lanes::add(t, Lanes::sub(Lanes::load(pp + m + 1), Lanes::load(po + m + 1)));
  } else {
    V u = Lanes::load(pp - m + 1);
#pragma GCC unroll 16
    for (int i = 2 - m; i <= m; ++i) u = Lanes::add(u, Lanes::load(pp + i));
    ho = Lanes::add(u, Lanes::load(po - m));
    he = Lanes::add(u, Lanes::sub(Lanes::load(pp - m), Lanes::load(po + m)));
  }
}

// out[2k] = e[k], out[2k + 1] = o[k] for k in [0, n).
inline void interleave(const std::uint16_t* __restrict e, const std::uint16_t* __restrict o, std::uint16_t* __restrict out,
                       int n) {
  for (int k = 0; k < n; ++k) {
    out[2 * k] = e[k];
    out[2 * k + 1] = o[k];
  }
}

template <int R>
void census_band_pairs(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws) {
  const int w = a.width(), h = a.height();
  const int D = a.num_disparities, mind = a.min_disparity;
  const int r = R > 0 ? R : a.window_size / 2;
  const int reach = r / 2 + 1;  // pairs a window reaches beyond its own on each side
  const CensusCost& cc = a.cost;
  const std::uint16_t cap = static_cast<std::uint16_t>(cc.cost_cap());
  const int slots = 2 * r + 1;  // rows y - r - 1 and y + r share a slot

  const std::size_t wpad = round_up(static_cast<std::size_t>(w), static_cast<std::size_t>(LB));
  const int np = static_cast<int>(wpad / 2);  // pairs per row, a multiple of L
  // P and O rows of a disparity, padded with the edge replicas (and a vector of slack).
  const std::size_t ppad = round_up(static_cast<std::size_t>(reach), L) + L;
  const std::size_t pstride = ppad + static_cast<std::size_t>(np) + ppad;
  // Feature rows: right pixels x - d for x in [0, wpad), d in [mind, mind + D).
  const std::size_t fpad = round_up(static_cast<std::size_t>(mind + D) + 128, 64);
  const std::size_t fstride = fpad + wpad + fpad;
  // H rows (even, odd) of a group, padded with kNone: the right WTA reads up to 2L + 4 pairs
  // beyond a row's end.
  const std::size_t hpad = 3 * L;
  const std::size_t hstride = hpad + static_cast<std::size_t>(np) + hpad;

  std::uint8_t* ring = ws.ring.reserve(static_cast<std::size_t>(slots) * static_cast<std::size_t>(D) * wpad + 64);
  std::uint16_t* vert = ws.vertical.reserve(static_cast<std::size_t>(D) * 2 * pstride + 64);
  std::uint8_t* frow = ws.right_rows.reserve(fstride * 12 + 64);
  // Left WTA state (6 rows), 2 kGroup H rows, right WTA state (2 rows), the row's results
  // interleaved (5 rows); state rows: even pixels in [0, np), odd in [np, 2 np).
  std::uint16_t* st = ws.lane_scratch.reserve(wpad * 13 + hstride * 2 * kGroup + 64);
  std::int16_t* right_disp = ws.right_disparity.reserve(wpad + 64);

  FeatureRows left_rows, right_rows;
  for (int k = 0; k < 6; ++k) {
    left_rows.plane[k] = frow + static_cast<std::size_t>(k) * fstride + fpad;
    right_rows.plane[k] = frow + static_cast<std::size_t>(6 + k) * fstride + fpad;
  }
  std::uint16_t* b1 = st;             // best cost so far
  std::uint16_t* i1 = st + wpad;      // its index p
  std::uint16_t* s2 = st + 2 * wpad;  // min cost over p with |p - i1| > 1
  std::uint16_t* pm2 = st + 3 * wpad; // min cost over p' <= p - 2
  std::uint16_t* c0 = st + 4 * wpad;  // cost at i1 - 1
  std::uint16_t* c2 = st + 5 * wpad;  // cost at i1 + 1
  // H of the group's disparities; the last pair of rows holds the previous group's last H
  // until it is overwritten.
  std::uint16_t* hb = st + 6 * wpad + hpad;
  auto hrow = [&](int j, int odd) { return hb + static_cast<std::size_t>(2 * j + odd) * hstride; };
  std::fill(hb - hpad, hb - hpad + hstride * 2 * kGroup, kNone);
  std::uint16_t* rbest = st + 6 * wpad + hstride * 2 * kGroup;
  std::uint16_t* ridx = rbest + wpad;
  std::uint16_t* natural = ridx + wpad;  // best, index, other, below, above in pixel order
  auto nat = [&](int k) { return natural + static_cast<std::size_t>(k) * wpad; };

  const CostTables tables(cc);
  const CostWeights kw(tables, static_cast<std::uint8_t>(cap), static_cast<std::uint8_t>(cc.gradient_cap));
  const bool small = cap <= 127;
  const bool use_i = cc.intensity_weight != 0, use_g = cc.gradient_weight != 0;
  const bool direct = cc.census_weight == 2 && !use_i && cc.gradient_weight == 1;  // the default weights

  auto slot_of = [&](int v) {
    return ring + static_cast<std::size_t>((v - (y0 - r)) % slots) * static_cast<std::size_t>(D) * wpad;
  };
  auto clamp_row = [&](int v) { return std::clamp(v, 0, h - 1); };
  auto prow = [&](int p) { return vert + static_cast<std::size_t>(p) * 2 * pstride + ppad; };
  auto orow = [&](int p) { return prow(p) + pstride; };
  const int xend = static_cast<int>(wpad);
  // Edge replicas (V[x] = V[0] left of the image, V[w - 1] right of it) of the pairs a window
  // reads: pairs [-reach, 0) and from the first pair with a pixel >= w to the last one read.
  // (With w odd that pair's even pixel is the image's last: its P - O stays exact whatever its
  // odd lane accumulated, as both rows add the same odd costs.)
  const int last_read = (w - 1) / 2 + reach;
  auto fix_edges = [&](std::uint16_t* P, std::uint16_t* O) {
    const auto first = static_cast<std::uint16_t>(P[0] - O[0]);
    const auto last = static_cast<std::uint16_t>(w % 2 == 0 ? O[w / 2 - 1] : P[w / 2] - O[w / 2]);
    for (int k = -reach; k < 0; ++k) {
      O[k] = first;
      P[k] = static_cast<std::uint16_t>(2 * first);
    }
    for (int k = w / 2; k <= last_read; ++k) {
      O[k] = last;
      P[k] = static_cast<std::uint16_t>(2 * last);
    }
  };

  // Column sums for the first row of the band.
  std::fill(vert, vert + static_cast<std::size_t>(D) * 2 * pstride, std::uint16_t{0});
  for (int v = y0 - r; v <= y0 + r; ++v) {
    std::uint8_t* s = slot_of(v);
    const int yy = clamp_row(v);
    feature_rows_of(a, yy, static_cast<int>(fpad), left_rows, right_rows, ws);
    for (int p = 0; p < D; ++p) {
      cost_row_any<true>(small, use_i, use_g, direct, left_rows, right_rows, mind + p, w, xend, kw,
                               s + static_cast<std::size_t>(p) * wpad, prow(p), orow(p));
    }
  }

  const V v_none = Lanes::set1(kNone);
  for (int y = y0; y < y1; ++y) {
    std::uint8_t* s_ring = nullptr;
    if (y > y0) {
      s_ring = slot_of(y + r);
      const int yy = clamp_row(y + r);
      feature_rows_of(a, yy, static_cast<int>(fpad), left_rows, right_rows, ws);
    }
    for (int x = 0; x < xend; x += L) {
      Lanes::store(b1 + x, v_none);
      Lanes::store(pm2 + x, v_none);
      Lanes::store(s2 + x, v_none);
      Lanes::store(i1 + x, Lanes::set1(0));
      Lanes::store(rbest + x, v_none);
      Lanes::store(ridx + x, v_none);
    }

    for (int p0 = 0; p0 < D; p0 += kGroup) {
      // Column sums of the group's disparities for row y: add row y + r, drop row y - r - 1.
      for (int j = 0; j < kGroup; ++j) {
        const int p = p0 + j;
        if (s_ring) {
          cost_row_any<false>(small, use_i, use_g, direct, left_rows, right_rows, mind + p, w, xend, kw,
                                    s_ring + static_cast<std::size_t>(p) * wpad, prow(p), orow(p));
        }
        fix_edges(prow(p), orow(p));
      }
      // Window sums and the left WTA of the even and the odd pixels, the state in registers
      // across the group.
      V vp[kGroup + 1];  // vp[j] = p0 + j - 1
      for (int j = 0; j <= kGroup; ++j) vp[j] = Lanes::set1(static_cast<std::uint16_t>(p0 + j - 1));
      for (int k0 = 0; k0 < np; k0 += L) {
        WtaState e(b1, i1, s2, pm2, c0, c2, hrow(kGroup - 1, 0), k0, vp[0]);
        WtaState o(b1 + np, i1 + np, s2 + np, pm2 + np, c0 + np, c2 + np, hrow(kGroup - 1, 1), k0, vp[0]);
        // Lanes of pixels >= w keep kNone in the H rows: they never win the right WTA.
        const bool tail = 2 * (k0 + L) > w;
        const M me = tail ? Lanes::range(k0, 0, (w + 1) / 2) : Lanes::all();
        const M mo = tail ? Lanes::range(k0, 0, w / 2) : Lanes::all();
#pragma GCC unroll 8
        for (int j = 0; j < kGroup; ++j) {
          V he, ho;
          pair_window<R>(prow(p0 + j) + k0, orow(p0 + j) + k0, r, he, ho);
          e.step(he, vp[j + 1]);
          o.step(ho, vp[j + 1]);
          Lanes::store_lanes(hrow(j, 0) + k0, me, he);
          Lanes::store_lanes(hrow(j, 1) + k0, mo, ho);
        }
        e.store(b1, i1, s2, pm2, c0, c2, k0);
        o.store(b1 + np, i1 + np, s2 + np, pm2 + np, c0 + np, c2 + np, k0);
      }
      // Right WTA: right pixel xr gets H[xr + d]. With d = 2 hd + (d & 1): the even right
      // pixel 2m reads H(2 (m + hd)) or H(2 (m + hd) + 1), the odd one 2m + 1 reads
      // H(2 (m + hd) + 1) or H(2 (m + hd + 1)). p ascending and strict < keep the smallest d.
      {
        const int d0 = mind + p0;
        const int m_end = std::min(np, static_cast<int>(round_up(static_cast<std::size_t>(std::max(0, (w - d0 + 1) / 2)), L)));
        const std::uint16_t* se[kGroup];
        const std::uint16_t* so[kGroup];
        for (int j = 0; j < kGroup; ++j) {
          const int d = d0 + j, hd = d / 2;
          se[j] = (d % 2 == 0 ? hrow(j, 0) : hrow(j, 1)) + hd;
          so[j] = (d % 2 == 0 ? hrow(j, 1) + hd : hrow(j, 0) + hd + 1);
        }
        for (int m = 0; m < m_end; m += L) {
          V rbe = Lanes::load(rbest + m), rie = Lanes::load(ridx + m);
          V rbo = Lanes::load(rbest + np + m), rio = Lanes::load(ridx + np + m);
#pragma GCC unroll 8
          for (int j = 0; j < kGroup; ++j) {
            const V he = Lanes::load(se[j] + m), ho = Lanes::load(so[j] + m);
            const M ke = Lanes::not_less(he, rbe), ko = Lanes::not_less(ho, rbo);
            rbe = Lanes::min(rbe, he);
            rbo = Lanes::min(rbo, ho);
            rie = Lanes::select(ke, rie, vp[j + 1]);
            rio = Lanes::select(ko, rio, vp[j + 1]);
          }
          Lanes::store(rbest + m, rbe);
          Lanes::store(ridx + m, rie);
          Lanes::store(rbest + np + m, rbo);
          Lanes::store(ridx + np + m, rio);
        }
      }
    }
    // The row's results in pixel order, then uniqueness, subpixel, LR check and output.
    interleave(b1, b1 + np, nat(0), np);
    interleave(i1, i1 + np, nat(1), np);
    interleave(s2, s2 + np, nat(2), np);
    interleave(c0, c0 + np, nat(3), np);
    interleave(c2, c2 + np, nat(4), np);
    for (int k = 0; k < np; ++k) {
      const std::uint16_t ve = ridx[k], vo = ridx[np + k];
      right_disp[2 * k] = ve == kNone ? std::int16_t{-1} : static_cast<std::int16_t>(mind + ve);
      right_disp[2 * k + 1] = vo == kNone ? std::int16_t{-1} : static_cast<std::int16_t>(mind + vo);
    }
    RowResult res{nat(0), nat(1), nat(2), nat(3), nat(4), right_disp};
    finish_row(res, w, D, mind, a.uniqueness_ratio, a.lr_tolerance, a.subpixel, a.out.row(y));
    if (!a.right_out.empty()) std::memcpy(a.right_out.row(y), right_disp, static_cast<std::size_t>(w) * sizeof(std::int16_t));
  }
}
#endif

template <int R>
void census_band_r(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws) {
#if defined(__AVX2__)
  census_band_pairs<R>(a, y0, y1, ws);
#else
  census_band_impl<R>(a, y0, y1, ws);
#endif
}

void census_band(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws) {
  switch (a.window_size / 2) {
    case 1: census_band_r<1>(a, y0, y1, ws); break;
    case 2: census_band_r<2>(a, y0, y1, ws); break;
    case 3: census_band_r<3>(a, y0, y1, ws); break;
    case 4: census_band_r<4>(a, y0, y1, ws); break;
    case 5: census_band_r<5>(a, y0, y1, ws); break;
    case 6: census_band_r<6>(a, y0, y1, ws); break;
    case 7: census_band_r<7>(a, y0, y1, ws); break;
    default: census_band_r<0>(a, y0, y1, ws); break;
  }
}

}  // namespace

const KernelTable table{gray_lightness_rows, bgr_rows, feature_rows, remap_rows, census_band};

}  // namespace stereo::detail::STEREO_KERNEL_NAMESPACE
