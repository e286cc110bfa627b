// Stage rectification (included by kernels.inc): gray rows remapped through a fixed-point table
// (integer source pixel and 5-bit fractions), bilinear.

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
