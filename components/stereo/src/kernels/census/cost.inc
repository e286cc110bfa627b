// Census matcher, the raw costs (included by kernels.inc): the feature rows of one image row,
// the weighted cost terms, and cost_row, compiled once per CostVariant so that its inner loop
// holds only the terms the weights use.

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

// The terms of the raw cost, from the weights (cost_variant).
enum class CostTerms {
  census,            // the census term alone
  census_intensity,  // census and intensity
  census_gradient,   // census and gradient
  all,               // census, intensity and gradient
  default_weights,   // census 2, gradient 1, no intensity: computed without the tables
};

// How a column sum trades the cost of the row leaving the window for the entering one's: the
// difference in signed bytes where the cost cap is at most 127 (the SIMD builds; the scalar
// build adds in 16 bits either way), the two costs in 16 bits otherwise.
enum class CostDelta { signed_bytes, words };

// The variant of cost_row a band runs: a template argument, so each one's loop is compiled
// with only its own terms.
struct CostVariant {
  CostTerms terms;
  CostDelta delta;
};

inline CostVariant cost_variant(const CensusCost& c) {
  const bool use_i = c.intensity_weight != 0, use_g = c.gradient_weight != 0;
  CostTerms terms = CostTerms::census;
  if (c.census_weight == 2 && !use_i && c.gradient_weight == 1)
    terms = CostTerms::default_weights;
  else if (use_i && use_g)
    terms = CostTerms::all;
  else if (use_i)
    terms = CostTerms::census_intensity;
  else if (use_g)
    terms = CostTerms::census_gradient;
  const bool small = static_cast<std::uint16_t>(c.cost_cap()) <= 127;
  return {terms, small ? CostDelta::signed_bytes : CostDelta::words};
}

// Raw costs of one row at disparity d (left pixel x, right pixel x - d) for x in [0, xend),
// LB pixels per step, as bytes:
//   c = T_census[hamming] + T_intensity[min(|dI|, 63)] + T_gradient[min(|dGx| + |dGy|, 63)]
// (the tables hold weight * min(term, cap) with caps <= 63, so this is the documented cost;
// cost_cap <= 255, so nothing wraps). Init: vr[x] += c, ring[x] = c; otherwise
// vr[x] += c - ring[x], ring[x] = c, the difference taken as Variant.delta says.
// CostTerms::default_weights (census 2, gradient 1, no intensity term): 2 x hamming (<= 24, so
// the table's min is void) as an addition and min(|dGx| + |dGy|, cap) without the tables, two
// table lookups (shuffles) fewer per vector; the same values as the tables give.
// The SIMD builds keep the column sums per pixel pair (census_band_pairs): vr is the row of
// pair sums P, odd the row of odd columns O; the scalar build one per pixel in vr (odd unused).
template <bool Init, CostVariant Variant>
void cost_row(const FeatureRows& lf, const FeatureRows& rf, int d, int w, int xend, const CostWeights& k,
              std::uint8_t* __restrict ring, std::uint16_t* __restrict vr,
              std::uint16_t* __restrict odd = nullptr) {
  using Bt = Bytes;
  [[maybe_unused]] constexpr bool Small = Variant.delta == CostDelta::signed_bytes;
  constexpr bool Direct = Variant.terms == CostTerms::default_weights;
  constexpr bool UseI = Variant.terms == CostTerms::census_intensity || Variant.terms == CostTerms::all;
  constexpr bool UseG = Variant.terms == CostTerms::census_gradient || Variant.terms == CostTerms::all;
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

// cost_row of the given terms and delta: a CostVariant known at run time, dispatched to the
// compiled ones.
template <bool Init, CostDelta Delta>
void cost_row_of(CostTerms terms, const FeatureRows& lf, const FeatureRows& rf, int d, int w, int xend,
                 const CostWeights& k, std::uint8_t* ring, std::uint16_t* vr, std::uint16_t* odd) {
  switch (terms) {
    case CostTerms::default_weights:
      cost_row<Init, CostVariant{CostTerms::default_weights, Delta}>(lf, rf, d, w, xend, k, ring, vr, odd);
      break;
    case CostTerms::all:
      cost_row<Init, CostVariant{CostTerms::all, Delta}>(lf, rf, d, w, xend, k, ring, vr, odd);
      break;
    case CostTerms::census_intensity:
      cost_row<Init, CostVariant{CostTerms::census_intensity, Delta}>(lf, rf, d, w, xend, k, ring, vr, odd);
      break;
    case CostTerms::census_gradient:
      cost_row<Init, CostVariant{CostTerms::census_gradient, Delta}>(lf, rf, d, w, xend, k, ring, vr, odd);
      break;
    case CostTerms::census:
      cost_row<Init, CostVariant{CostTerms::census, Delta}>(lf, rf, d, w, xend, k, ring, vr, odd);
      break;
  }
}

template <bool Init>
void cost_row_any(CostVariant v, const FeatureRows& lf, const FeatureRows& rf, int d, int w, int xend,
                  const CostWeights& k, std::uint8_t* ring, std::uint16_t* vr, std::uint16_t* odd = nullptr) {
  if (v.delta == CostDelta::signed_bytes)
    cost_row_of<Init, CostDelta::signed_bytes>(v.terms, lf, rf, d, w, xend, k, ring, vr, odd);
  else
    cost_row_of<Init, CostDelta::words>(v.terms, lf, rf, d, w, xend, k, ring, vr, odd);
}
