#include "stereo/deinterleave.hpp"

#include <gtest/gtest.h>

#include <array>

#include "test_images.hpp"

namespace stereo {
namespace {

TEST(Deinterleave, ByteIOfAGroupGoesToCameraMapI) {
  // One row, two pixel groups of three bytes; byte order (camera 2, 0, 1).
  cv::Mat raw = (cv::Mat_<std::uint8_t>(1, 6) << 20, 0, 10, 21, 1, 11);
  const std::array map{2, 0, 1};
  const auto cams = deinterleave(raw, map);
  ASSERT_EQ(cams.size(), 3u);
  EXPECT_EQ(cams[0].at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(cams[0].at<std::uint8_t>(0, 1), 1);
  EXPECT_EQ(cams[1].at<std::uint8_t>(0, 1), 11);
  EXPECT_EQ(cams[2].at<std::uint8_t>(0, 0), 20);
}

TEST(Deinterleave, RoundTripsExactlyForTwoAndThreeCameras) {
  for (std::vector<int> map : {std::vector<int>{0, 1}, {1, 0}, {0, 1, 2}, {2, 1, 0}, {1, 2, 0}}) {
    std::vector<cv::Mat> cams;
    for (std::size_t i = 0; i < map.size(); ++i) cams.push_back(test::random_image({37, 11}, static_cast<std::uint32_t>(i + 1)));
    const cv::Mat raw = interleave(cams, map);
    EXPECT_EQ(raw.cols, 37 * static_cast<int>(map.size()));
    const auto back = deinterleave(raw, map);
    ASSERT_EQ(back.size(), cams.size());
    for (std::size_t i = 0; i < cams.size(); ++i) EXPECT_EQ(cv::norm(back[i], cams[i], cv::NORM_INF), 0.0);
    // A multi-channel raw image (CV_8UC2 / CV_8UC3) reads the same.
    const cv::Mat multi = raw.reshape(static_cast<int>(map.size()));
    const auto back2 = deinterleave(multi, map);
    for (std::size_t i = 0; i < cams.size(); ++i) EXPECT_EQ(cv::norm(back2[i], cams[i], cv::NORM_INF), 0.0);
  }
}

TEST(Deinterleave, RejectsBadMappingsAndSizes) {
  const cv::Mat raw = test::random_image({30, 4}, 1);
  EXPECT_THROW(deinterleave(raw, std::vector<int>{0, 0}), Error);
  EXPECT_THROW(deinterleave(raw, std::vector<int>{0, 1, 3}), Error);
  EXPECT_THROW(deinterleave(raw, std::vector<int>{0}), Error);
  EXPECT_THROW(deinterleave(test::random_image({31, 4}, 1), std::vector<int>{0, 1}), Error);
  try {
    deinterleave(raw, std::vector<int>{1, 1});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("byte_to_camera"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stereo
