#include "stereo/evaluation.hpp"

#include <gtest/gtest.h>

#include "stereo/error.hpp"

namespace stereo {
namespace {

TEST(Evaluation, CountsBadPixelsDensityAndInvalidsAsBad) {
  // Ground truth 10 everywhere except one unknown pixel; estimates: exact, +1.5, +3, invalid.
  cv::Mat gt = (cv::Mat_<std::uint8_t>(1, 5) << 10, 10, 10, 10, 0);
  cv::Mat est = (cv::Mat_<float>(1, 5) << 10.0f, 11.5f, 13.0f, 0.0f, 7.0f);
  const Evaluation e = evaluate(est, gt);
  EXPECT_EQ(e.ground_truth_pixels, 4u);
  EXPECT_EQ(e.valid_pixels, 3u);
  EXPECT_DOUBLE_EQ(e.bad1, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(e.bad2, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(e.density, 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(e.bad2_with_invalid, 2.0 / 4.0);
  cv::Mat kitti;
  est.convertTo(kitti, CV_16U, 256.0);
  EXPECT_DOUBLE_EQ(evaluate(kitti, gt).bad2_with_invalid, 0.5);
  EXPECT_THROW(evaluate(est, cv::Mat(2, 5, CV_8UC1)), Error);
}

}  // namespace
}  // namespace stereo
