// Census matcher in pixel pairs (included by kernels.inc; the SIMD builds): the band of rows
// [y0, y1), the same results as census_band_impl with fewer operations.
#if defined(__AVX2__)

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

// The scratch rows of census_band_pairs with window radius r.
inline BandLayout pairs_layout(const CensusBandArgs& a, int r) {
  const int w = a.width(), D = a.num_disparities, mind = a.min_disparity;
  const int reach = r / 2 + 1;  // pairs a window reaches beyond its own on each side
  BandLayout l;
  l.width_padded = round_up(static_cast<std::size_t>(w), static_cast<std::size_t>(LB));
  const std::size_t wpad = l.width_padded, np = wpad / 2;
  l.ring_rows = static_cast<std::size_t>(2 * r + 1) *
                static_cast<std::size_t>(D);  // rows y - r - 1 and y + r share a slot
  // The P and the O row of each disparity, padded with the edge replicas (and a vector of slack).
  l.sum_rows = 2 * static_cast<std::size_t>(D);
  l.sum_pad = round_up(static_cast<std::size_t>(reach), L) + L;
  l.sum_stride = l.sum_pad + np + l.sum_pad;
  // Feature rows: right pixels x - d for x in [0, wpad), d in [mind, mind + D).
  l.feature_pad = round_up(static_cast<std::size_t>(mind + D) + 128, 64);
  l.feature_stride = l.feature_pad + wpad + l.feature_pad;
  // H rows (even, odd) of a group, padded with kNone: the right WTA reads up to 2L + 4 pairs
  // beyond a row's end.
  l.h_rows = 2 * kGroup;
  l.h_pad = 3 * L;
  l.h_stride = l.h_pad + np + l.h_pad;
  l.right_pad = 0;
  l.right_stride = wpad;
  l.natural_rows = 5;  // best, index, other, below, above in pixel order
  l.right_disparity = wpad;
  return l;
}

// The state rows (left and right WTA) hold the even pixels in [0, np), the odd in [np, 2 np).
template <int R>
void census_band_pairs(const CensusBandArgs& a, int y0, int y1, CensusWorkspace& ws) {
  const int w = a.width(), h = a.height();
  const int D = a.num_disparities, mind = a.min_disparity;
  const int r = R > 0 ? R : a.window_size / 2;
  const int reach = r / 2 + 1;  // pairs a window reaches beyond its own on each side
  const CensusCost& cc = a.cost;
  const std::uint16_t cap = static_cast<std::uint16_t>(cc.cost_cap());
  const int slots = 2 * r + 1;  // rows y - r - 1 and y + r share a slot

  const BandLayout lay = pairs_layout(a, r);
  const BandScratch s = lay_out(lay, ws);
  // Copies, filled row by row (feature_rows_of): s itself never escapes to a call, so its
  // pointers stay in registers.
  FeatureRows left_rows = s.left, right_rows = s.right;
  const std::size_t wpad = lay.width_padded, pstride = lay.sum_stride, hstride = lay.h_stride;
  const std::size_t fpad = lay.feature_pad;
  const int np = static_cast<int>(wpad / 2);  // pairs per row, a multiple of L
  const LeftWtaRows& wta = s.wta;
  const LeftWtaRows wta_odd = wta.from(static_cast<std::size_t>(np));
  // H of the group's disparities; the last pair of rows holds the previous group's last H
  // until it is overwritten.
  std::uint16_t* hb = s.h;
  auto hrow = [&](int j, int odd) { return hb + static_cast<std::size_t>(2 * j + odd) * hstride; };
  std::uint16_t* rbest = s.right_best;
  std::uint16_t* ridx = s.right_index;
  auto nat = [&](int k) { return s.natural + static_cast<std::size_t>(k) * wpad; };
  std::int16_t* right_disp = s.right_disparity;

  const CostTables tables(cc);
  const CostWeights kw(tables, static_cast<std::uint8_t>(cap), static_cast<std::uint8_t>(cc.gradient_cap));
  const CostVariant variant = cost_variant(cc);

  auto slot_of = [&](int v) {
    return s.ring + static_cast<std::size_t>((v - (y0 - r)) % slots) * static_cast<std::size_t>(D) * wpad;
  };
  auto clamp_row = [&](int v) { return std::clamp(v, 0, h - 1); };
  auto prow = [&](int p) { return s.sums + static_cast<std::size_t>(p) * 2 * pstride + lay.sum_pad; };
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
  std::fill(s.sums, s.sums + s.sums_size, std::uint16_t{0});
  for (int v = y0 - r; v <= y0 + r; ++v) {
    std::uint8_t* slot = slot_of(v);
    const int yy = clamp_row(v);
    feature_rows_of(a, yy, static_cast<int>(fpad), left_rows, right_rows, ws);
    for (int p = 0; p < D; ++p) {
      cost_row_any<true>(variant, left_rows, right_rows, mind + p, w, xend, kw, slot + static_cast<std::size_t>(p) * wpad, prow(p),
                         orow(p));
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
      WtaState::reset(wta, x);
      Lanes::store(rbest + x, v_none);
      Lanes::store(ridx + x, v_none);
    }

    for (int p0 = 0; p0 < D; p0 += kGroup) {
      // Column sums of the group's disparities for row y: add row y + r, drop row y - r - 1.
      for (int j = 0; j < kGroup; ++j) {
        const int p = p0 + j;
        if (s_ring) {
          cost_row_any<false>(variant, left_rows, right_rows, mind + p, w, xend, kw, s_ring + static_cast<std::size_t>(p) * wpad,
                              prow(p), orow(p));
        }
        fix_edges(prow(p), orow(p));
      }
      // Window sums and the left WTA of the even and the odd pixels, the state in registers
      // across the group.
      V vp[kGroup + 1];  // vp[j] = p0 + j - 1
      for (int j = 0; j <= kGroup; ++j) vp[j] = Lanes::set1(static_cast<std::uint16_t>(p0 + j - 1));
      for (int k0 = 0; k0 < np; k0 += L) {
        WtaState e(wta, hrow(kGroup - 1, 0), k0, vp[0]);
        WtaState o(wta_odd, hrow(kGroup - 1, 1), k0, vp[0]);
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
        e.store(wta, k0);
        o.store(wta_odd, k0);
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
    interleave(wta.best, wta_odd.best, nat(0), np);
    interleave(wta.index, wta_odd.index, nat(1), np);
    interleave(wta.other, wta_odd.other, nat(2), np);
    interleave(wta.below, wta_odd.below, nat(3), np);
    interleave(wta.above, wta_odd.above, nat(4), np);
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
