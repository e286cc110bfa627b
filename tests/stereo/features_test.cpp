#include "stereo/features.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "stereo/thread_pool.hpp"
#include "test_images.hpp"

namespace stereo {
namespace {

// The features written plainly from their definition in features.hpp.
FeatureImage reference_features(const cv::Mat& g) {
  FeatureImage f;
  f.resize(g.cols, g.rows);
  auto at = [&](int x, int y) -> int { return g.at<std::uint8_t>(std::clamp(y, 0, g.rows - 1), std::clamp(x, 0, g.cols - 1)); };
  for (int y = 0; y < g.rows; ++y) {
    for (int x = 0; x < g.cols; ++x) {
      const std::size_t i = f.index(x, y);
      f.intensity[i] = static_cast<std::uint8_t>(at(x, y));
      int sx = 0, sy = 0;
      for (int k = -1; k <= 1; ++k) {
        const int wgt = k == 0 ? 2 : 1;
        sx += wgt * (at(x + 1, y + k) - at(x - 1, y + k));
        sy += wgt * (at(x + k, y + 1) - at(x + k, y - 1));
      }
      f.gradient_x[i] = static_cast<std::int16_t>(std::clamp(sx >= 0 ? sx / 4 : -((-sx + 3) / 4), -128, 127));  // floor
      f.gradient_y[i] = static_cast<std::int16_t>(std::clamp(sy >= 0 ? sy / 4 : -((-sy + 3) / 4), -128, 127));
      std::uint32_t code = 0;
      int bit = 0;
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          if (dx == 0 && dy == 0) continue;
          if (at(x + dx, y + dy) < at(x, y)) code |= 1u << bit;
          ++bit;
        }
      }
      f.census[i] = code;
    }
  }
  return f;
}

void expect_equal(const FeatureImage& a, const FeatureImage& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_TRUE(a.intensity == b.intensity);
  EXPECT_TRUE(a.gradient_x == b.gradient_x);
  EXPECT_TRUE(a.gradient_y == b.gradient_y);
  EXPECT_TRUE(a.census == b.census);
}

class Features : public testing::TestWithParam<Isa> {};

TEST_P(Features, MatchThePlainReferenceBitExact) {
  ThreadPool pool(2);
  for (cv::Size s : {cv::Size(1, 1), cv::Size(3, 2), cv::Size(77, 31), cv::Size(200, 9)}) {
    const cv::Mat g = test::random_image(s, 4);
    FeatureImage f;
    compute_features(view<const std::uint8_t>(g), f, GetParam(), &pool);
    expect_equal(f, reference_features(g));
  }
}
INSTANTIATE_TEST_SUITE_P(Isa, Features, testing::ValuesIn(supported_isas()), test::isa_name);

}  // namespace
}  // namespace stereo
