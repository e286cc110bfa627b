#include "test_images.hpp"

#include <opencv2/imgproc.hpp>

namespace stereo::test {

cv::Mat random_image(cv::Size size, std::uint32_t seed, int type) {
  cv::Mat m(size, type);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

cv::Mat smooth_random_image(cv::Size size, std::uint32_t seed) {
  cv::Mat m = random_image(size, seed);
  cv::GaussianBlur(m, m, {3, 3}, 0.8);
  return m;
}

Difference compare(const cv::Mat& a, const cv::Mat& b, double tolerance, cv::Rect roi) {
  if (roi.empty()) roi = cv::Rect({0, 0}, a.size());
  cv::Mat diff;
  cv::absdiff(a(roi), b(roi), diff);
  diff = diff.reshape(1);
  Difference d;
  cv::minMaxLoc(diff, nullptr, &d.max);
  d.count = cv::countNonZero(diff > tolerance);
  return d;
}

std::vector<Isa> simd_isas() {
  std::vector<Isa> out;
  for (Isa isa : supported_isas()) {
    if (isa != Isa::scalar) out.push_back(isa);
  }
  return out;
}

std::string isa_name(const testing::TestParamInfo<Isa>& info) { return to_string(info.param); }

}  // namespace stereo::test
