// Census matcher, the band (included by kernels.inc, after the other census files): the
// algorithm and the dispatch on window radius and ISA.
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
// The scalar build runs this algorithm on one-lane vectors (census_band_impl, band_pixels.inc);
// the SIMD builds keep the column sums per pixel pair instead (census_band_pairs,
// band_pairs.inc), which computes the same sums with fewer operations: both are tested
// bit-exact against a plain reference.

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
