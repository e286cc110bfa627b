// Stage features (included by kernels.inc): intensity, Sobel gradients and 5x5 census of gray
// rows.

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
