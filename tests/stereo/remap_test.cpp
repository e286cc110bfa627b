#include "stereo/remap_table.hpp"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo/rectifier.hpp"
#include "stereo/thread_pool.hpp"
#include "test_images.hpp"

namespace stereo {
namespace {

// A smooth distortion that also reaches outside the source (border pixels read as 0).
void make_maps(cv::Size s, cv::Mat& mx, cv::Mat& my) {
  mx.create(s, CV_32FC1);
  my.create(s, CV_32FC1);
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      const float u = static_cast<float>(x) / static_cast<float>(s.width) - 0.5f;
      const float v = static_cast<float>(y) / static_cast<float>(s.height) - 0.5f;
      mx.at<float>(y, x) = static_cast<float>(x) * 1.05f - 3.3f + 9.0f * u * v + 0.37f;
      my.at<float>(y, x) = static_cast<float>(y) * 0.97f + 2.1f + 6.0f * u * u - 0.61f;
    }
  }
}

// Stated tolerance: +-1 gray level against cv::remap(INTER_LINEAR, BORDER_CONSTANT) (same
// 1/32 pixel quantisation; OpenCV rounds 15-bit weights, we use exact 10-bit ones).
TEST(RemapTable, MatchesOpenCvWithinOneLevel) {
  const cv::Size s(203, 97);
  cv::Mat mx, my;
  make_maps(s, mx, my);
  const cv::Mat src = test::random_image(s, 5);
  cv::Mat theirs, ours(s, CV_8UC1);
  cv::remap(src, theirs, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  const RemapTable table(mx, my, s);
  table.apply(view<const std::uint8_t>(src), view<std::uint8_t>(ours), Isa::scalar);
  const auto d = test::compare(ours, theirs, 1.0);
  EXPECT_EQ(d.count, 0) << "max " << d.max;
}

class RemapSimd : public testing::TestWithParam<Isa> {};

TEST_P(RemapSimd, IsBitExactWithScalarOnThreads) {
  const cv::Size s(333, 121);
  cv::Mat mx, my;
  make_maps(s, mx, my);
  const cv::Mat src = test::random_image(s, 9);
  cv::Mat a(s, CV_8UC1), b(s, CV_8UC1);
  const RemapTable table(mx, my, s);
  ThreadPool pool(3);
  table.apply(view<const std::uint8_t>(src), view<std::uint8_t>(a), Isa::scalar);
  table.apply(view<const std::uint8_t>(src), view<std::uint8_t>(b), GetParam(), &pool);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}
INSTANTIATE_TEST_SUITE_P(Isa, RemapSimd, testing::ValuesIn(test::simd_isas()), test::isa_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(RemapSimd);

TEST(Rectifier, MatchesOpenCvRemapOfTheSameCalibration) {
  const cv::Size s(320, 240);
  StereoCalibration c = StereoCalibration::ideal(s, 300.0, 0.1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.2, 0.05, 0.001, -0.001, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.18, 0.04, 0, 0.001, 0);
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), c.R);
  c.rectify();
  const Rectifier rect(c, 2);
  const cv::Mat left = test::smooth_random_image(s, 1), right = test::smooth_random_image(s, 2);
  cv::Mat lo, ro;
  rect.rectify(left, right, lo, ro);
  cv::Mat mx, my, expected;
  cv::initUndistortRectifyMap(c.K1, c.D1, c.R1, c.P1, s, CV_32FC1, mx, my);
  cv::remap(left, expected, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  EXPECT_EQ(test::compare(lo, expected, 1.0).count, 0);
  cv::initUndistortRectifyMap(c.K2, c.D2, c.R2, c.P2, s, CV_32FC1, mx, my);
  cv::remap(right, expected, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  EXPECT_EQ(test::compare(ro, expected, 1.0).count, 0);
}

TEST(Rectifier, RefusesImagesOfAnotherSize) {
  const Rectifier rect(StereoCalibration::ideal({64, 48}, 50, 0.1), 1);
  cv::Mat lo, ro;
  const cv::Mat img = test::random_image({80, 48}, 1);
  EXPECT_THROW(rect.rectify(img, img, lo, ro), Error);
}

}  // namespace
}  // namespace stereo
