// Census matcher, one pixel per lane (included by kernels.inc; the scalar build): the band of
// rows [y0, y1), the reference path the SIMD builds' census_band_pairs is tested against.
#if !defined(__AVX2__)

// The scratch rows of census_band_impl with window radius r.
inline BandLayout pixels_layout(const CensusBandArgs& a, int r) {
  const int w = a.width(), D = a.num_disparities, mind = a.min_disparity;
  BandLayout l;
  l.width_padded = round_up(static_cast<std::size_t>(w), static_cast<std::size_t>(LB));  // LB >= L
  const std::size_t wpad = l.width_padded;
  l.ring_rows = static_cast<std::size_t>(2 * r + 1) *
                static_cast<std::size_t>(D);  // rows y - r - 1 and y + r share a slot
  // V rows: [pad | wpad | pad], pads at least r (edge replicas) plus a vector of slack.
  l.sum_rows = static_cast<std::size_t>(D);
  l.sum_pad = round_up(static_cast<std::size_t>(r), 32) + 64;
  l.sum_stride = l.sum_pad + wpad + round_up(static_cast<std::size_t>(r) + 32, 32) + 64;
  // Feature rows: right pixels x - d for x in [0, wpad), d in [mind, mind + D).
  l.feature_pad = round_up(static_cast<std::size_t>(std::abs(mind) + D) + 128, 64);
  l.feature_stride = l.feature_pad + wpad + l.feature_pad;
  // H rows of one group, padded with kNone (the right WTA reads them shifted by up to L + kGroup).
  l.h_rows = kGroup;
  l.h_pad = 64;
  l.h_stride = l.h_pad + wpad + l.h_pad;
  // Right WTA state, indexed by xr (from -right_pad on).
  l.right_pad = l.feature_pad;
  l.right_stride = l.right_pad + wpad + l.feature_pad;
  l.right_disparity = static_cast<std::size_t>(w);
  return l;
}

// See census_matcher.hpp for the definitions. R is the window radius when known at compile
// time, 0 to take it at run time.
template <int R>
void census_band_impl(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws) {
  const int w = a.width(), h = a.height();
  const int D = a.num_disparities, mind = a.min_disparity;
  const int r = R > 0 ? R : a.window_size / 2;
  const CensusCost& cc = a.cost;
  const std::uint16_t cap = static_cast<std::uint16_t>(cc.cost_cap());
  const int slots = 2 * r + 1;  // rows y - r - 1 and y + r share a slot

  const BandLayout lay = pixels_layout(a, r);
  const BandScratch s = lay_out(lay, ws);
  // Copies, filled row by row (feature_rows_of): s itself never escapes to a call, so its
  // pointers stay in registers.
  FeatureRows left_rows = s.left, right_rows = s.right;
  const std::size_t wpad = lay.width_padded, vstride = lay.sum_stride, hstride = lay.h_stride;
  const std::size_t fpad = lay.feature_pad, roff = lay.right_pad, rstride = lay.right_stride;
  const LeftWtaRows& wta = s.wta;
  // H of the group's disparities, row j at hb + j * hstride; the last row holds the previous
  // group's last H until it is overwritten.
  std::uint16_t* hb = s.h;
  std::uint16_t* rbest = s.right_best;
  std::uint16_t* ridx = s.right_index;
  std::int16_t* right_disp = s.right_disparity;

  const CostTables tables(cc);
  const CostWeights kw(tables, static_cast<std::uint8_t>(cap), static_cast<std::uint8_t>(cc.gradient_cap));
  const CostVariant variant = cost_variant(cc);

  auto slot_of = [&](int v) {
    return s.ring + static_cast<std::size_t>((v - (y0 - r)) % slots) * static_cast<std::size_t>(D) * wpad;
  };
  auto clamp_row = [&](int v) { return std::clamp(v, 0, h - 1); };
  auto vrow = [&](int p) { return s.sums + static_cast<std::size_t>(p) * vstride + lay.sum_pad; };
  const int xend = static_cast<int>(wpad);

  // Vertical sums for the first row of the band.
  std::fill(s.sums, s.sums + s.sums_size, std::uint16_t{0});
  for (int v = y0 - r; v <= y0 + r; ++v) {
    std::uint8_t* slot = slot_of(v);
    const int yy = clamp_row(v);
    feature_rows_of(a, yy, static_cast<int>(fpad), left_rows, right_rows, ws);
    for (int p = 0; p < D; ++p) {
      cost_row_any<true>(variant, left_rows, right_rows, mind + p, w, xend, kw,
                         slot + static_cast<std::size_t>(p) * wpad, vrow(p));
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
    for (int x = 0; x < xend; x += L) WtaState::reset(wta, x);
    std::fill(rbest - roff, rbest - roff + rstride, kNone);
    std::fill(ridx - roff, ridx - roff + rstride, kNone);

    for (int p0 = 0; p0 < D; p0 += kGroup) {
      // Vertical sums of the group's disparities for row y: add row y + r, drop row y - r - 1.
      for (int j = 0; j < kGroup; ++j) {
        const int p = p0 + j;
        std::uint16_t* vr = vrow(p);
        if (s_ring) {
          cost_row_any<false>(variant, left_rows, right_rows, mind + p, w, xend, kw, s_ring + static_cast<std::size_t>(p) * wpad, vr);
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
        WtaState left(wta, hb + (kGroup - 1) * hstride, x, vp[0]);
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
        left.store(wta, x);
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
    RowResult res{wta.best, wta.index, wta.other, wta.below, wta.above, right_disp};
    finish_row(res, w, D, mind, a.uniqueness_ratio, a.lr_tolerance, a.subpixel, a.out.row(y));
    if (!a.right_out.empty()) std::memcpy(a.right_out.row(y), right_disp, static_cast<std::size_t>(w) * sizeof(std::int16_t));
  }
}
#endif
