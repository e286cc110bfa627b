#include "stereo/census_matcher.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "stereo/evaluation.hpp"
#include "stereo/synthetic_scene.hpp"
#include "test_images.hpp"

namespace stereo {
namespace {

struct Reference {
  cv::Mat disparity;                // CV_16UC1, KITTI
  std::vector<int> right;           // right->left integer disparity, -1 = none
};

// The census backend written plainly from census_matcher.hpp: the full cost volume with
// direct window sums, then both winner-take-alls, uniqueness, LR check and subpixel.
Reference reference_match(const FeatureImage& L, const FeatureImage& R, const MatcherParameters& p, const CensusCost& c) {
  const int w = L.width, h = L.height, D = p.num_disparities, mind = p.min_disparity, r = p.window_size / 2;
  auto raw = [&](int x, int y, int d) {
    const int xr = x - d;
    if (xr < 0 || xr >= w) return c.cost_cap();
    const std::size_t i = L.index(x, y), j = R.index(xr, y);
    return c.census_weight * std::popcount(L.census[i] ^ R.census[j]) +
           c.intensity_weight * std::min(std::abs(L.intensity[i] - R.intensity[j]), c.intensity_cap) +
           c.gradient_weight * std::min(std::abs(L.gradient_x[i] - R.gradient_x[j]) + std::abs(L.gradient_y[i] - R.gradient_y[j]),
                                        c.gradient_cap);
  };
  std::vector<int> A(static_cast<std::size_t>(w) * h * D);
  auto a = [&](int x, int y, int k) -> int& { return A[(static_cast<std::size_t>(y) * w + x) * D + k]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < D; ++k) {
        int s = 0;
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) s += raw(std::clamp(x + dx, 0, w - 1), std::clamp(y + dy, 0, h - 1), mind + k);
        a(x, y, k) = s;
      }
  Reference out;
  out.disparity = cv::Mat::zeros(h, w, CV_16UC1);
  out.right.assign(static_cast<std::size_t>(w) * h, -1);
  for (int y = 0; y < h; ++y) {
    for (int xr = 0; xr < w; ++xr) {
      int best = -1, bc = 0;
      for (int k = 0; k < D; ++k) {
        const int x = xr + mind + k;
        if (x < 0 || x >= w) continue;
        if (best < 0 || a(x, y, k) < bc) { best = k; bc = a(x, y, k); }
      }
      out.right[static_cast<std::size_t>(y) * w + xr] = best < 0 ? -1 : mind + best;
    }
    for (int x = 0; x < w; ++x) {
      int best = 0;
      for (int k = 1; k < D; ++k) if (a(x, y, k) < a(x, y, best)) best = k;
      const int bc = a(x, y, best);
      bool ok = true;
      for (int k = 0; k < D && p.uniqueness_ratio > 0; ++k) {
        if (std::abs(k - best) > 1 && static_cast<long long>(a(x, y, k)) * (100 - p.uniqueness_ratio) < static_cast<long long>(bc) * 100) ok = false;
      }
      const int d = mind + best, xr = x - d;
      if (xr < 0 || xr >= w) ok = false;
      if (ok && p.lr_tolerance >= 0) {
        const int dr = out.right[static_cast<std::size_t>(y) * w + xr];
        ok = dr >= 0 && std::abs(dr - d) <= p.lr_tolerance;
      }
      int value = d * 256;
      if (p.subpixel && best > 0 && best < D - 1) {
        const int c0 = a(x, y, best - 1), c2 = a(x, y, best + 1), den = c0 + c2 - 2 * bc;
        if (den > 0) value += static_cast<int>(std::lround(128.0 * (c0 - c2) / den));
      }
      if (ok && value > 0) out.disparity.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(std::min(value, 65535));
    }
  }
  return out;
}

struct Case {
  int min_disparity, num_disparities, window, uniqueness, lr;
  bool subpixel;
  CensusCost cost;
};

// A shifted smooth random pair of size s: a real match exists, plus noise so costs vary.
std::pair<cv::Mat, cv::Mat> shifted_pair(cv::Size s) {
  cv::Mat left = test::smooth_random_image({s.width + 24, s.height}, 3);
  cv::Mat right = left(cv::Rect(11, 0, s.width, s.height)).clone();
  left = left(cv::Rect(0, 0, s.width, s.height)).clone();
  cv::Mat noise = test::random_image(s, 8);
  cv::addWeighted(right, 0.9, noise, 0.1, 0, right);
  return {left, right};
}

// The census matcher on isa against the plain reference, for case k: disparities and right
// disparities bit-exact.
void expect_matches_reference(const cv::Mat& left, const cv::Mat& right, const Case& k, Isa isa) {
  const cv::Size s = left.size();
  MatcherParameters p;
  p.min_disparity = k.min_disparity;
  p.num_disparities = k.num_disparities;
  p.window_size = k.window;
  p.uniqueness_ratio = k.uniqueness;
  p.lr_tolerance = k.lr;
  p.subpixel = k.subpixel;
  p.threads = 2;
  CensusMatcher m(p, k.cost, isa);
  FeatureImage fl, fr;
  m.compute_features(view<const std::uint8_t>(left), fl);
  m.compute_features(view<const std::uint8_t>(right), fr);
  cv::Mat disp(s, CV_16UC1), rdisp(s, CV_16SC1);
  m.match(fl, fr, view<std::uint16_t>(disp), view<std::int16_t>(rdisp));
  const Reference ref = reference_match(fl, fr, p, k.cost);
  EXPECT_EQ(cv::norm(disp, ref.disparity, cv::NORM_INF), 0.0)
      << "case D=" << k.num_disparities << " min=" << k.min_disparity << " w=" << k.window;
  int right_mismatch = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x)
      right_mismatch += rdisp.at<std::int16_t>(y, x) != ref.right[static_cast<std::size_t>(y) * s.width + x];
  EXPECT_EQ(right_mismatch, 0) << "case D=" << k.num_disparities;
  EXPECT_GT(cv::countNonZero(disp), s.area() / 4);
}

class CensusMatching : public testing::TestWithParam<Isa> {};

TEST_P(CensusMatching, MatchesThePlainReferenceBitExact) {
  const cv::Size s(93, 37);
  const auto [left, right] = shifted_pair(s);
  const std::vector<Case> cases = {
      {0, 32, 5, 10, 1, true, {}},
      {3, 48, 9, 0, 0, false, {}},
      {0, 16, 3, 15, -1, true, {2, 1, 20, 2, 30}},
      {1, 64, 7, 5, 2, true, {6, 0, 32, 3, 30}},
      // Window radius not specialised at compile time (the run-time horizontal sum).
      {2, 16, 17, 10, 1, true, {}},
      // All three cost terms and a large uniqueness ratio.
      {5, 80, 11, 40, 0, true, {3, 2, 40, 1, 30}},
      // Byte-difference path of the column sums (cost cap <= 127) with every term, at the
      // boundary (cap 127) and below it, and caps at their maximum (63).
      {0, 32, 9, 10, 1, true, {1, 1, 63, 1, 40}},
      {4, 48, 5, 10, 1, true, {2, 1, 20, 1, 39}},
      {0, 16, 7, 0, 1, false, {0, 1, 63, 1, 63}},
  };
  for (const Case& k : cases) expect_matches_reference(left, right, k, GetParam());
}

// The cost terms the cases above leave out (census alone; census and intensity), each with the
// column sums' cost difference in signed bytes (cost cap <= 127) and in 16 bits: every
// compiled variant of the raw cost (CostVariant in kernels/census/cost.inc) is bit-exact.
TEST_P(CensusMatching, EveryCostVariantMatchesThePlainReferenceBitExact) {
  const cv::Size s(93, 37);
  const auto [left, right] = shifted_pair(s);
  const std::vector<Case> cases = {
      {0, 32, 9, 10, 1, true, {2, 0, 32, 0, 32}},  // census, cap 48
      {3, 48, 7, 10, 1, true, {8, 0, 32, 0, 32}},  // census, cap 192
      {0, 32, 9, 10, 1, true, {2, 1, 40, 0, 32}},  // census and intensity, cap 88
      {1, 48, 5, 5, 1, true, {4, 2, 40, 0, 32}},   // census and intensity, cap 176
  };
  for (const Case& k : cases) expect_matches_reference(left, right, k, GetParam());
}

TEST(CensusCostLimits, CapsAbove63AndCostsAbove255AreRejectedByName) {
  auto message = [](const CensusCost& c) {
    try {
      CensusMatcher m({}, c, Isa::scalar);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({2, 1, 64, 1, 32}).find("intensity_cap must be <= 63"), std::string::npos);
  EXPECT_NE(message({2, 0, 32, 1, 64}).find("gradient_cap must be <= 63"), std::string::npos);
  EXPECT_NE(message({9, 0, 32, 1, 63}).find("[1, 255]"), std::string::npos);
  EXPECT_EQ(message({}), "");
}

TEST_P(CensusMatching, SimdPathEqualsScalarPathOnLargerImages) {
  if (GetParam() == Isa::scalar) GTEST_SKIP() << "reference path";
  const SyntheticScene scene = make_random_dot_scene({{320, 200}, 5, {}, 9});
  MatcherParameters p;
  p.num_disparities = 64;
  p.speckle_window = 50;
  p.threads = 2;
  CensusMatcher scalar(p, {}, Isa::scalar), simd(p, {}, GetParam());
  cv::Mat a, b;
  scalar.compute(scene.left, scene.right, a);
  simd.compute(scene.left, scene.right, b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST_P(CensusMatching, SimdPathEqualsScalarPathOnOddWidthsWithRightDisparities) {
  if (GetParam() == Isa::scalar) GTEST_SKIP() << "reference path";
  // Widths that are not a multiple of any vector width, so every tail path runs (odd ones, whose
  // last pixel pair is half outside the image, and an even one), and one that is (no padding).
  for (const int width : {333, 161, 200, 256}) {
    const cv::Size s(width, 45);
    cv::Mat left = test::smooth_random_image({s.width + 40, s.height}, 5);
    cv::Mat right = left(cv::Rect(17, 0, s.width, s.height)).clone();
    left = left(cv::Rect(0, 0, s.width, s.height)).clone();
    cv::Mat noise = test::random_image(s, 6);
    cv::addWeighted(right, 0.85, noise, 0.15, 0, right);
    for (const int window : {13, 9, 19, 15}) {
      MatcherParameters p;
      p.min_disparity = 7;
      p.num_disparities = 96;
      p.window_size = window;
      p.uniqueness_ratio = 5;
      p.lr_tolerance = 1;
      p.subpixel = true;
      p.threads = 2;
      const CensusCost cost{4, 1, 16, 1, 40};
      CensusMatcher scalar(p, cost, Isa::scalar), simd(p, cost, GetParam());
      FeatureImage fl, fr;
      scalar.compute_features(view<const std::uint8_t>(left), fl);
      scalar.compute_features(view<const std::uint8_t>(right), fr);
      cv::Mat a(s, CV_16UC1), b(s, CV_16UC1), ra(s, CV_16SC1), rb(s, CV_16SC1);
      scalar.match(fl, fr, view<std::uint16_t>(a), view<std::int16_t>(ra));
      simd.match(fl, fr, view<std::uint16_t>(b), view<std::int16_t>(rb));
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "width " << width << " window " << window;
      EXPECT_EQ(cv::norm(ra, rb, cv::NORM_INF), 0.0) << "width " << width << " window " << window;
      EXPECT_GT(cv::countNonZero(a), s.area() / 4);
    }
  }
}

TEST_P(CensusMatching, ComputeWithFeaturesInTheBandsEqualsFeaturesThenMatch) {
  // compute() computes each feature row inside the matching bands; match() reads a feature
  // image computed before. Odd size, several bands per thread, a window that is not the default.
  cv::Mat left = test::smooth_random_image({331, 301}, 21);
  cv::Mat right = left.clone();
  left(cv::Rect(31, 0, 300, 301)).copyTo(right(cv::Rect(0, 0, 300, 301)));  // disparity 31
  for (const int window : {9, 11}) {
    MatcherParameters p;
    p.num_disparities = 48;
    p.window_size = window;
    p.speckle_window = 0;
    p.threads = 2;
    CensusMatcher m(p, {}, GetParam());
    cv::Mat fused, staged(left.size(), CV_16UC1);
    m.compute(left, right, fused);
    EXPECT_GT(m.timings().features, 0.0);
    FeatureImage fl, fr;
    m.compute_features(view<const std::uint8_t>(left), fl);
    m.compute_features(view<const std::uint8_t>(right), fr);
    m.match(fl, fr, view<std::uint16_t>(staged));
    EXPECT_EQ(m.timings().features, 0.0);
    EXPECT_EQ(cv::norm(fused, staged, cv::NORM_INF), 0.0) << "window " << window;
    EXPECT_GT(cv::countNonZero(fused), left.total() / 2);
  }
}

TEST_P(CensusMatching, RecoversTheSyntheticSceneExactlyWhereVisible) {
  const SyntheticScene scene = make_random_dot_scene({{256, 160}, 6, {}, 4});
  MatcherParameters p;
  p.num_disparities = 48;
  p.window_size = 7;
  p.subpixel = false;
  p.threads = 2;
  CensusMatcher m(p, {}, GetParam());
  cv::Mat disp;
  m.compute(scene.left, scene.right, disp);
  // Pixels whose whole support (window + census + Sobel) sees one visible surface.
  cv::Mat edges;
  cv::Mat d8;
  scene.disparity.convertTo(d8, CV_8U);
  cv::Mat grad;
  cv::morphologyEx(d8, grad, cv::MORPH_GRADIENT, cv::Mat());
  cv::Mat bad = (grad > 0) | (scene.visible == 0);
  const int margin = p.window_size / 2 + 3;
  cv::dilate(bad, bad, cv::Mat(), {-1, -1}, margin);
  cv::Mat truth;
  scene.disparity.convertTo(truth, CV_16U, 256.0);
  int checked = 0, wrong = 0;
  for (int y = margin; y < disp.rows - margin; ++y)
    for (int x = margin; x < disp.cols - margin; ++x) {
      if (bad.at<std::uint8_t>(y, x)) continue;
      ++checked;
      wrong += disp.at<std::uint16_t>(y, x) != truth.at<std::uint16_t>(y, x);
    }
  EXPECT_GT(checked, disp.total() / 3);
  EXPECT_EQ(wrong, 0) << "of " << checked;
}
INSTANTIATE_TEST_SUITE_P(Isa, CensusMatching, testing::ValuesIn(supported_isas()), test::isa_name);

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(CensusMatcherErrors, NameTheParameterOrTheSizes) {
  MatcherParameters p;
  p.num_disparities = 100;
  EXPECT_NE(message_of([&] { CensusMatcher m(p); }).find("num_disparities"), std::string::npos);
  p.num_disparities = 128;
  p.window_size = 8;
  EXPECT_NE(message_of([&] { CensusMatcher m(p); }).find("window_size"), std::string::npos);
  p.window_size = 31;
  EXPECT_NE(message_of([&] { CensusMatcher m(p); }).find("window_size"), std::string::npos);
  p.window_size = 9;
  EXPECT_NE(message_of([&] { CensusMatcher m(p, {20, 0, 0, 0, 0}); }).find("census cost"), std::string::npos);
  CensusMatcher m(p);
  cv::Mat out;
  const cv::Mat a = test::random_image({100, 40}, 1), b = test::random_image({101, 40}, 2);
  const std::string sizes = message_of([&] { m.compute(a, b, out); });
  EXPECT_NE(sizes.find("100x40"), std::string::npos) << sizes;
  EXPECT_NE(sizes.find("101x40"), std::string::npos) << sizes;
  const std::string wide = message_of([&] { m.compute(a, a, out); });  // 128 > width 100
  EXPECT_NE(wide.find("num_disparities"), std::string::npos) << wide;
  EXPECT_NE(wide.find("100"), std::string::npos) << wide;
  EXPECT_NE(message_of([&] { m.compute(cv::Mat(), cv::Mat(), out); }).find("empty"), std::string::npos);
  EXPECT_THROW(m.compute(cv::Mat(40, 200, CV_8UC3), cv::Mat(40, 200, CV_8UC3), out), Error);
}

}  // namespace
}  // namespace stereo
