// The kernels, compiled once per ISA into namespace stereo::detail::STEREO_KERNEL_NAMESPACE.
// Plain loops are left to the auto-vectoriser (the file's -m flags pick the instruction set);
// the census matcher and the remap use intrinsics through the Lanes traits below, and the
// scalar build runs the very same algorithm on one-lane "vectors", so every path computes
// bit-identical results.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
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

void feature_rows(ConstGrayView gray, FeatureImage& f, int y0, int y1) {
  const int w = gray.width, h = gray.height;
  // Rows padded by 2 replicated pixels on each side, so the loops below have no borders.
  std::vector<std::uint8_t> padded(static_cast<std::size_t>(5 * (w + 4)));
  auto pad = [&](int k) { return padded.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(w + 4) + 2; };
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(3 * w));
  for (int y = y0; y < y1; ++y) {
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
    std::uint8_t* __restrict intensity = f.intensity.data() + f.index(0, y);
    std::int16_t* __restrict gx = f.gradient_x.data() + f.index(0, y);
    std::int16_t* __restrict gy = f.gradient_y.data() + f.index(0, y);
    for (int x = 0; x < w; ++x) {
      intensity[x] = mid[x];
      const int sx = (up[x + 1] - up[x - 1]) + 2 * (mid[x + 1] - mid[x - 1]) + (dn[x + 1] - dn[x - 1]);
      const int sy = (dn[x - 1] + 2 * dn[x] + dn[x + 1]) - (up[x - 1] + 2 * up[x] + up[x + 1]);
      gx[x] = static_cast<std::int16_t>(sx >> 2);
      gy[x] = static_cast<std::int16_t>(sy >> 2);
    }
    // Census bits gathered in three byte planes (8 neighbours each): byte-wide compares and
    // ORs vectorise over 32/64 pixels, the 32-bit code is assembled once at the end.
    std::fill(bytes.begin(), bytes.end(), std::uint8_t{0});
    int bit = 0;
    for (int dy = 0; dy < 5; ++dy) {
      const std::uint8_t* __restrict r = pad(dy);
      for (int dx = -2; dx <= 2; ++dx) {
        if (dy == 2 && dx == 0) continue;
        std::uint8_t* __restrict b = bytes.data() + static_cast<std::size_t>(bit >> 3) * static_cast<std::size_t>(w);
        const std::uint8_t value = static_cast<std::uint8_t>(1u << (bit & 7));
        for (int x = 0; x < w; ++x) b[x] = static_cast<std::uint8_t>(b[x] | (r[x + dx] < mid[x] ? value : 0));
        ++bit;
      }
    }
    std::uint32_t* __restrict c = f.census.data() + f.index(0, y);
    const std::uint8_t* __restrict b0 = bytes.data();
    const std::uint8_t* __restrict b1 = b0 + w;
    const std::uint8_t* __restrict b2 = b1 + w;
    for (int x = 0; x < w; ++x) c[x] = static_cast<std::uint32_t>(b0[x]) | static_cast<std::uint32_t>(b1[x]) << 8 | static_cast<std::uint32_t>(b2[x]) << 16;
  }
}

// ---- lanes: 16-bit vectors of the census matcher -----------------------------------------

#if defined(__AVX512BW__)
struct Lanes {
  using V = __m512i;
  using M = __mmask32;
  static constexpr int kLanes = 32;
  static V set1(std::uint16_t v) { return _mm512_set1_epi16(static_cast<short>(v)); }
  static V load(const std::uint16_t* p) { return _mm512_loadu_si512(p); }
  static void store(std::uint16_t* p, V v) { _mm512_storeu_si512(p, v); }
  static V load_u8(const std::uint8_t* p) { return _mm512_cvtepu8_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p))); }
  static void store_u8(std::uint8_t* p, V v) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), _mm512_cvtepi16_epi8(v)); }
  static V add(V a, V b) { return _mm512_add_epi16(a, b); }
  static V sub(V a, V b) { return _mm512_sub_epi16(a, b); }
  static V min(V a, V b) { return _mm512_min_epu16(a, b); }
  static V mul(V a, V b) { return _mm512_mullo_epi16(a, b); }
  static V absdiff(V a, V b) { return _mm512_abs_epi16(_mm512_sub_epi16(a, b)); }
  static V xor_(V a, V b) { return _mm512_xor_si512(a, b); }
  static V popcount(V x) {
#if defined(__AVX512BITALG__)
    return _mm512_popcnt_epi16(x);
#else
    const V lut = _mm512_broadcast_i32x4(_mm_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4));
    const V nib = _mm512_set1_epi8(0x0f);
    const V lo = _mm512_shuffle_epi8(lut, _mm512_and_si512(x, nib));
    const V hi = _mm512_shuffle_epi8(lut, _mm512_and_si512(_mm512_srli_epi16(x, 4), nib));
    return _mm512_maddubs_epi16(_mm512_add_epi8(lo, hi), _mm512_set1_epi8(1));
#endif
  }
  static M less(V a, V b) { return _mm512_cmplt_epu16_mask(a, b); }
  static M less_equal(V a, V b) { return _mm512_cmple_epu16_mask(a, b); }
  static M equal(V a, V b) { return _mm512_cmpeq_epi16_mask(a, b); }
  static V select(M m, V if_true, V if_false) { return _mm512_mask_mov_epi16(if_false, m, if_true); }
  static int count(M m) { return __builtin_popcount(m); }
  static int first(M m) { return m ? __builtin_ctz(m) : -1; }
  // Lanes [lo, hi) of a vector whose lane 0 is number `base`.
  static M range(int base, int lo, int hi) {
    const int a = std::clamp(lo - base, 0, 32), b = std::clamp(hi - base, 0, 32);
    const std::uint64_t upto_b = b >= 32 ? 0xffffffffull : ((1ull << b) - 1);
    const std::uint64_t upto_a = a >= 32 ? 0xffffffffull : ((1ull << a) - 1);
    return static_cast<M>(upto_b & ~upto_a);
  }
  // Lane 0 = top lane of prev, lane i = cur[i - 1].
  static V shift_up(V prev, V cur) {
    const V idx = _mm512_set_epi16(30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14, 13, 12, 11, 10, 9,
                                   8, 7, 6, 5, 4, 3, 2, 1, 0, 63);
    return _mm512_permutex2var_epi16(cur, idx, prev);
  }
  static std::uint16_t lane(V v, int i) {
    return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm512_castsi512_si128(_mm512_permutexvar_epi16(_mm512_set1_epi16(static_cast<short>(i)), v))));
  }
  static std::uint16_t hmin(V v) {
    const __m256i m = _mm256_min_epu16(_mm512_castsi512_si256(v), _mm512_extracti64x4_epi64(v, 1));
    const __m128i m2 = _mm_min_epu16(_mm256_castsi256_si128(m), _mm256_extracti128_si256(m, 1));
    return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(m2)));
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
  static V load_u8(const std::uint8_t* p) { return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p))); }
  static void store_u8(std::uint8_t* p, V v) {
    const __m128i packed = _mm_packus_epi16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(p), packed);
  }
  static V add(V a, V b) { return _mm256_add_epi16(a, b); }
  static V sub(V a, V b) { return _mm256_sub_epi16(a, b); }
  static V min(V a, V b) { return _mm256_min_epu16(a, b); }
  static V mul(V a, V b) { return _mm256_mullo_epi16(a, b); }
  static V absdiff(V a, V b) { return _mm256_abs_epi16(_mm256_sub_epi16(a, b)); }
  static V xor_(V a, V b) { return _mm256_xor_si256(a, b); }
  static V popcount(V x) {
    const V lut = _mm256_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2,
                                   3, 3, 4);
    const V nib = _mm256_set1_epi8(0x0f);
    const V lo = _mm256_shuffle_epi8(lut, _mm256_and_si256(x, nib));
    const V hi = _mm256_shuffle_epi8(lut, _mm256_and_si256(_mm256_srli_epi16(x, 4), nib));
    return _mm256_maddubs_epi16(_mm256_add_epi8(lo, hi), _mm256_set1_epi8(1));
  }
  // Masks are vectors of all-ones / all-zero lanes.
  static M less(V a, V b) {  // unsigned a < b  <=>  min(a, b) != b
    return _mm256_xor_si256(_mm256_cmpeq_epi16(_mm256_min_epu16(a, b), b), _mm256_set1_epi16(-1));
  }
  static M less_equal(V a, V b) { return _mm256_cmpeq_epi16(_mm256_min_epu16(a, b), a); }
  static M equal(V a, V b) { return _mm256_cmpeq_epi16(a, b); }
  static V select(M m, V if_true, V if_false) { return _mm256_blendv_epi8(if_false, if_true, m); }
  static unsigned bits(M m) { return static_cast<unsigned>(_pext_u32(static_cast<unsigned>(_mm256_movemask_epi8(m)), 0x55555555u)); }
  static int count(M m) { return __builtin_popcount(bits(m)); }
  static int first(M m) {
    const unsigned b = bits(m);
    return b ? __builtin_ctz(b) : -1;
  }
  static M range(int base, int lo, int hi) {
    const V iota = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    const V a = _mm256_set1_epi16(static_cast<short>(std::clamp(lo - base, -1, 16)));
    const V b = _mm256_set1_epi16(static_cast<short>(std::clamp(hi - base, -1, 16)));
    // a <= i < b  (signed)
    return _mm256_andnot_si256(_mm256_cmpgt_epi16(a, iota), _mm256_cmpgt_epi16(b, iota));
  }
  static V shift_up(V prev, V cur) {
    const V carry = _mm256_permute2x128_si256(prev, cur, 0x21);  // [prev.hi, cur.lo]
    return _mm256_alignr_epi8(cur, carry, 14);
  }
  static std::uint16_t lane(V v, int i) {
    const __m256i d = _mm256_permutevar8x32_epi32(v, _mm256_set1_epi32(i >> 1));
    return static_cast<std::uint16_t>(static_cast<unsigned>(_mm256_cvtsi256_si32(d)) >> (16 * (i & 1)));
  }
  static std::uint16_t hmin(V v) {
    const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(m)));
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
  static V load_u8(const std::uint8_t* p) { return *p; }
  static void store_u8(std::uint8_t* p, V v) { *p = static_cast<std::uint8_t>(v); }
  static V add(V a, V b) { return static_cast<V>(a + b); }
  static V sub(V a, V b) { return static_cast<V>(a - b); }
  static V min(V a, V b) { return std::min(a, b); }
  static V mul(V a, V b) { return static_cast<V>(a * b); }
  static V absdiff(V a, V b) {
    return static_cast<V>(std::abs(static_cast<std::int16_t>(a) - static_cast<std::int16_t>(b)));
  }
  static V xor_(V a, V b) { return static_cast<V>(a ^ b); }
  static V popcount(V x) { return static_cast<V>(__builtin_popcount(x)); }
  static M less(V a, V b) { return a < b; }
  static M less_equal(V a, V b) { return a <= b; }
  static M equal(V a, V b) { return a == b; }
  static V select(M m, V if_true, V if_false) { return m ? if_true : if_false; }
  static int count(M m) { return m ? 1 : 0; }
  static int first(M m) { return m ? 0 : -1; }
  static M range(int base, int lo, int hi) { return base >= lo && base < hi; }
  static V shift_up(V prev, V) { return prev; }
  static std::uint16_t lane(V v, int) { return v; }
  static std::uint16_t hmin(V v) { return v; }
};
#endif

using V = Lanes::V;
using M = Lanes::M;
constexpr int L = Lanes::kLanes;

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

constexpr std::uint16_t kNone = 0xffff;

// Rounded 128 * num / den for |num| <= den, den > 0 (half away from zero, like lround).
// A double division has twice the throughput of idiv; it is exact here: the quotient is a
// ratio of small integers, never within double rounding error of a .5 boundary it does not
// sit on exactly.
inline int round_ratio_128(int num, int den) {
  const double q = 128.0 * num / den;
  return static_cast<int>(q >= 0 ? q + 0.5 : q - 0.5);
}

// One band of rows [y0, y1): costs, aggregation, both winner-take-alls, uniqueness, LR check,
// subpixel. See census_matcher.hpp for the definitions. C is the number of vectors per
// pixel (padded disparities / lanes) known at compile time, so the aggregated costs and the
// right->left state stay in registers; C == 0 takes it at run time (the one-lane scalar path).
template <int C>
void census_band_impl(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws) {
  const FeatureImage& fl = *a.left;
  const FeatureImage& fr = *a.right;
  const int w = fl.width, h = fl.height;
  const int D = a.num_disparities, mind = a.min_disparity;
  const int chunks = C > 0 ? C : (D + L - 1) / L;
  constexpr int kMax = C > 0 ? C : 256;
  const int Dp = chunks * L;
  const int r = a.window_size / 2, win = a.window_size;
  const CensusCost& cc = a.cost;
  const std::uint16_t cap = static_cast<std::uint16_t>(cc.cost_cap());
  const std::size_t row_costs = static_cast<std::size_t>(w) * static_cast<std::size_t>(Dp);
  const int slots = win + 1;

  std::uint8_t* ring = ws.ring.reserve(row_costs * static_cast<std::size_t>(slots) + 64);
  std::uint16_t* vert = ws.vertical.reserve(row_costs + 64);
  // Reversed right features with `pad` entries on both sides: entry k holds right pixel
  // w - 1 - (k - pad), so for left pixel x the lanes d = mind .. mind + Dp - 1 are contiguous.
  const int pad = Dp + std::abs(mind) + 64;
  const std::size_t plane = static_cast<std::size_t>(w + 2 * pad);
  std::uint16_t* rrow = ws.right_rows.reserve(plane * 5);
  std::uint16_t* r_lo = rrow;
  std::uint16_t* r_hi = rrow + plane;
  std::uint16_t* r_in = rrow + 2 * plane;
  std::uint16_t* r_gx = rrow + 3 * plane;
  std::uint16_t* r_gy = rrow + 4 * plane;
  std::uint16_t* tmp = ws.lane_scratch.reserve(static_cast<std::size_t>(Dp) * 3 + 64);
  std::int16_t* right_disp = ws.right_disparity.reserve(static_cast<std::size_t>(w));
  std::int16_t* left_best = ws.left_best.reserve(static_cast<std::size_t>(w));
  std::int32_t* left_value = ws.left_value.reserve(static_cast<std::size_t>(w));

  const V v_wc = Lanes::set1(static_cast<std::uint16_t>(cc.census_weight));
  const V v_wi = Lanes::set1(static_cast<std::uint16_t>(cc.intensity_weight));
  const V v_ti = Lanes::set1(static_cast<std::uint16_t>(cc.intensity_cap));
  const V v_wg = Lanes::set1(static_cast<std::uint16_t>(cc.gradient_weight));
  const V v_tg = Lanes::set1(static_cast<std::uint16_t>(cc.gradient_cap));
  const V v_cap = Lanes::set1(cap);
  const bool use_i = cc.intensity_weight != 0, use_g = cc.gradient_weight != 0;

  auto load_right_row = [&](int yy) {
    for (int k = 0; k < w + 2 * pad; ++k) {
      const int xr = std::clamp(w - 1 - (k - pad), 0, w - 1);
      const std::size_t i = fr.index(xr, yy);
      const std::uint32_t c = fr.census[i];
      r_lo[k] = static_cast<std::uint16_t>(c & 0xffff);
      r_hi[k] = static_cast<std::uint16_t>(c >> 16);
      r_in[k] = fr.intensity[i];
      r_gx[k] = static_cast<std::uint16_t>(fr.gradient_x[i]);
      r_gy[k] = static_cast<std::uint16_t>(fr.gradient_y[i]);
    }
  };
  // Raw costs of left pixel (x, yy) for all disparity vectors, handed to sink(c, cost).
  auto raw_costs = [&](int x, int yy, auto&& sink) {
    const std::size_t i = fl.index(x, yy);
    const V lo = Lanes::set1(static_cast<std::uint16_t>(fl.census[i] & 0xffff));
    const V hi = Lanes::set1(static_cast<std::uint16_t>(fl.census[i] >> 16));
    const V in = Lanes::set1(fl.intensity[i]);
    const V gx = Lanes::set1(static_cast<std::uint16_t>(fl.gradient_x[i]));
    const V gy = Lanes::set1(static_cast<std::uint16_t>(fl.gradient_y[i]));
    // Lanes p with 0 <= x - mind - p < w have a right pixel.
    const bool edge = x - mind - (Dp - 1) < 0 || x - mind > w - 1;
    const std::size_t k0 = static_cast<std::size_t>(w - 1 - x + mind + pad);
    for (int c = 0; c < chunks; ++c) {
      const std::size_t k = k0 + static_cast<std::size_t>(c * L);
      V cost = Lanes::mul(Lanes::add(Lanes::popcount(Lanes::xor_(lo, Lanes::load(r_lo + k))),
                                     Lanes::popcount(Lanes::xor_(hi, Lanes::load(r_hi + k)))),
                          v_wc);
      if (use_i) cost = Lanes::add(cost, Lanes::mul(Lanes::min(Lanes::absdiff(in, Lanes::load(r_in + k)), v_ti), v_wi));
      if (use_g) {
        const V dg = Lanes::add(Lanes::absdiff(gx, Lanes::load(r_gx + k)), Lanes::absdiff(gy, Lanes::load(r_gy + k)));
        cost = Lanes::add(cost, Lanes::mul(Lanes::min(dg, v_tg), v_wg));
      }
      if (edge) cost = Lanes::select(Lanes::range(c * L, x - mind - w + 1, x - mind + 1), cost, v_cap);
      sink(c, cost);
    }
  };

  auto slot_of = [&](int v) { return ring + static_cast<std::size_t>((v - (y0 - r)) % slots) * row_costs; };
  auto clamp_row = [&](int v) { return std::clamp(v, 0, h - 1); };

  // Vertical sums for the first row of the band.
  std::fill(vert, vert + row_costs, std::uint16_t{0});
  for (int v = y0 - r; v <= y0 + r; ++v) {
    std::uint8_t* s = slot_of(v);
    const int yy = clamp_row(v);
    load_right_row(yy);
    for (int x = 0; x < w; ++x) {
      const std::size_t o = static_cast<std::size_t>(x) * static_cast<std::size_t>(Dp);
      raw_costs(x, yy, [&](int c, V cost) {
        Lanes::store_u8(s + o + c * L, cost);
        Lanes::store(vert + o + c * L, Lanes::add(Lanes::load(vert + o + c * L), cost));
      });
    }
  }

  const M pad_mask = Lanes::range((chunks - 1) * L, D, Dp);  // lanes beyond D in the last chunk
  const V v_none = Lanes::set1(kNone);
  const int u = a.uniqueness_ratio;
  const int last_lane = (D - 1) % L;  // lane D - 1 is in the last vector, chunks - 1

  V agg[kMax]{}, rm[kMax]{}, rx[kMax]{};  // aggregated costs; right WTA: best cost, x of the best
  V cw[kMax]{};                            // aggregated costs as the winner-take-alls see them
  // Cost of disparity index p from the registers (a scalar load right after the vector
  // stores would wait for store forwarding).
  auto cost_at = [&](int p) -> int {
    if constexpr (L == 1) {
      return cw[p];
    } else {
      const int ci = p / L;
      V v = cw[0];
      for (int c = 1; c < chunks; ++c) v = c == ci ? cw[c] : v;
      return Lanes::lane(v, p % L);
    }
  };
  for (int y = y0; y < y1; ++y) {
    std::uint8_t* s_new = nullptr;
    const std::uint8_t* s_old = nullptr;
    const int yy = clamp_row(y + r);
    if (y > y0) {
      s_new = slot_of(y + r);
      s_old = slot_of(y - r - 1);
      load_right_row(yy);
    }
    for (int c = 0; c < chunks; ++c) {
      rm[c] = v_none;
      rx[c] = Lanes::set1(0);
    }
    for (int x = 0; x < w; ++x) right_disp[x] = -1;

    for (int x = 0; x < w + r; ++x) {
      if (s_new && x < w) {
        const std::size_t o = static_cast<std::size_t>(x) * static_cast<std::size_t>(Dp);
        raw_costs(x, yy, [&](int c, V cost) {
          const std::size_t oc = o + static_cast<std::size_t>(c * L);
          const V old = Lanes::load_u8(s_old + oc);
          Lanes::store_u8(s_new + oc, cost);
          Lanes::store(vert + oc, Lanes::add(Lanes::sub(Lanes::load(vert + oc), old), cost));
        });
      }
      const int xb = x - r;
      if (xb < 0) continue;
      // Horizontal running sum over columns clamp(xb - r .. xb + r).
      if (xb == 0) {
        for (int c = 0; c < chunks; ++c) {
          V s = Lanes::set1(0);
          for (int k = -r; k <= r; ++k) {
            s = Lanes::add(s, Lanes::load(vert + static_cast<std::size_t>(std::clamp(k, 0, w - 1)) * static_cast<std::size_t>(Dp) + c * L));
          }
          agg[c] = s;
        }
      } else {
        const std::uint16_t* in = vert + static_cast<std::size_t>(std::min(xb + r, w - 1)) * static_cast<std::size_t>(Dp);
        const std::uint16_t* out = vert + static_cast<std::size_t>(std::max(xb - r - 1, 0)) * static_cast<std::size_t>(Dp);
        for (int c = 0; c < chunks; ++c) agg[c] = Lanes::sub(Lanes::add(agg[c], Lanes::load(in + c * L)), Lanes::load(out + c * L));
      }
      const V vxb = Lanes::set1(static_cast<std::uint16_t>(xb));
      V mn = v_none;
      for (int c = 0; c < chunks; ++c) {
        // Costs as the winner-take-alls see them: lanes beyond D never win.
        const V cost = c == chunks - 1 ? Lanes::select(pad_mask, v_none, agg[c]) : agg[c];
        cw[c] = cost;
        mn = Lanes::min(mn, cost);
        // Right WTA: lane p tracks right pixel xb - mind - p; strict < keeps the smallest d.
        const M better = Lanes::less(cost, rm[c]);
        rm[c] = Lanes::select(better, cost, rm[c]);
        rx[c] = Lanes::select(better, vxb, rx[c]);
      }
      // Left WTA.
      const std::uint16_t best = Lanes::hmin(mn);
      const V vb = Lanes::set1(best);
      int bp = -1;
      for (int c = 0; c < chunks; ++c) {
        const int f = Lanes::first(Lanes::equal(cw[c], vb));
        if (f >= 0) {
          bp = c * L + f;
          break;
        }
      }
      bool ok = bp >= 0 && best != kNone;
      if (ok && u > 0 && best > 0) {
        // Another d (|d - bp| > 1) with cost * (100 - u) < best * 100 makes the match ambiguous.
        const long long t = (static_cast<long long>(best) * 100 - 1) / (100 - u);
        const V vt = Lanes::set1(static_cast<std::uint16_t>(std::min<long long>(t, kNone - 1)));
        int n = 0;
        for (int c = 0; c < chunks; ++c) n += Lanes::count(Lanes::less_equal(cw[c], vt));
        for (int q = std::max(bp - 1, 0); q <= std::min(bp + 1, D - 1); ++q) n -= cost_at(q) <= t ? 1 : 0;
        ok = n == 0;
      }
      left_best[xb] = static_cast<std::int16_t>(ok ? bp : -1);
      if (ok) {
        int value = (mind + bp) * 256;
        if (a.subpixel && bp > 0 && bp < D - 1) {
          const int c0 = cost_at(bp - 1), c1 = best, c2 = cost_at(bp + 1);
          const int denom = c0 + c2 - 2 * c1;
          if (denom > 0) value += round_ratio_128(c0 - c2, denom);
        }
        left_value[xb] = value;
      }
      // The right pixel in lane D - 1 has seen all its candidates.
      {
        const int xr = xb - mind - (D - 1);
        if (xr >= 0 && xr < w) {
          const std::uint16_t m = Lanes::lane(rm[chunks - 1], last_lane);
          const int xbest = Lanes::lane(rx[chunks - 1], last_lane);
          right_disp[xr] = m == kNone ? std::int16_t{-1} : static_cast<std::int16_t>(xbest - xr);
        }
      }
      for (int c = chunks - 1; c > 0; --c) {
        rm[c] = Lanes::shift_up(rm[c - 1], rm[c]);
        rx[c] = Lanes::shift_up(rx[c - 1], rx[c]);
      }
      rm[0] = Lanes::shift_up(v_none, rm[0]);
      rx[0] = Lanes::shift_up(Lanes::set1(0), rx[0]);
    }
    // Right pixels still tracked after the last column: lane p holds xr = w - mind - p.
    {
      std::uint16_t* m_all = tmp;
      std::uint16_t* x_all = tmp + Dp;
      for (int c = 0; c < chunks; ++c) {
        Lanes::store(m_all + c * L, rm[c]);
        Lanes::store(x_all + c * L, rx[c]);
      }
      for (int p = 0; p < D; ++p) {
        const int xr = w - mind - p;
        if (xr >= 0 && xr < w) right_disp[xr] = m_all[p] == kNone ? -1 : static_cast<std::int16_t>(x_all[p] - xr);
      }
    }
    // LR check and output.
    std::uint16_t* out = a.out.row(y);
    for (int x = 0; x < w; ++x) {
      const int bp = left_best[x];
      std::uint16_t o = 0;
      if (bp >= 0) {
        const int d = mind + bp;
        const int xr = x - d;
        bool ok = xr >= 0 && xr < w;
        if (ok && a.lr_tolerance >= 0) ok = right_disp[xr] >= 0 && std::abs(right_disp[xr] - d) <= a.lr_tolerance;
        if (ok && left_value[x] > 0) o = static_cast<std::uint16_t>(std::min(left_value[x], 65535));
      }
      out[x] = o;
    }
    if (!a.right_out.empty()) std::memcpy(a.right_out.row(y), right_disp, static_cast<std::size_t>(w) * sizeof(std::int16_t));
  }
}

template <int... Cs>
void census_band_dispatch(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws, std::integer_sequence<int, Cs...>) {
  const int chunks = (a.num_disparities + L - 1) / L;
  bool done = false;
  ((chunks == Cs + 1 ? (census_band_impl<Cs + 1>(a, y0, y1, ws), done = true) : false), ...);
  if (!done) census_band_impl<0>(a, y0, y1, ws);
}

void census_band(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws) {
  if constexpr (L == 1) census_band_impl<0>(a, y0, y1, ws);
  else census_band_dispatch(a, y0, y1, ws, std::make_integer_sequence<int, 256 / L>());
}

}  // namespace

const KernelTable table{gray_lightness_rows, bgr_rows, feature_rows, remap_rows, census_band};

}  // namespace stereo::detail::STEREO_KERNEL_NAMESPACE
