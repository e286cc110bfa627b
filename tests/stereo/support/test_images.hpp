#pragma once
// Shared helpers of the stereo tests.

#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "stereo/isa.hpp"

namespace stereo::test {

/// Uniform random 8-bit image.
cv::Mat random_image(cv::Size size, std::uint32_t seed, int type = CV_8UC1);
/// Random image smoothed a little, closer to camera images (census bits less random).
cv::Mat smooth_random_image(cv::Size size, std::uint32_t seed);
/// Count of pixels where |a - b| > tolerance, and the largest difference.
struct Difference {
  int count = 0;
  double max = 0;
};
Difference compare(const cv::Mat& a, const cv::Mat& b, double tolerance, cv::Rect roi = {});
/// The SIMD ISAs of this CPU (without scalar and automatic).
std::vector<Isa> simd_isas();
std::string isa_name(const testing::TestParamInfo<Isa>& info);

}  // namespace stereo::test
