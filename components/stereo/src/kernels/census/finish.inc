// Census matcher, the end of a row (included by kernels.inc): uniqueness, LR check, subpixel
// and output of the winner-take-alls' results (RowResult), per ISA.

// Rounded 128 * num / den for |num| <= den, den > 0 (half away from zero, like lround).
// A double division has twice the throughput of idiv; it is exact here: the quotient is a
// ratio of small integers, never within double rounding error of a .5 boundary it does not
// sit on exactly.
inline int round_ratio_128(int num, int den) {
  const double q = 128.0 * num / den;
  return static_cast<int>(q >= 0 ? q + 0.5 : q - 0.5);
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
