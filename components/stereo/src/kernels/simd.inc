// The SIMD helpers of the census matcher (included by kernels.inc): Lanes, 16-bit vectors, and
// Bytes, 8-bit vectors, each defined for AVX-512, AVX2 and as one scalar lane, as the
// translation unit's flags select.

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
