// Stage demosaic (included by kernels.inc): Bayer mosaic rows to gray (lightness) or BGR rows
// by bilinear interpolation.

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
