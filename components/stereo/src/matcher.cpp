#include "stereo/matcher.hpp"

#include "stereo/census_matcher.hpp"
#include "stereo/error.hpp"
#include "stereo/opencv_bm_matcher.hpp"
#include "stereo/opencv_sgbm_matcher.hpp"

namespace stereo {
namespace {
std::string size_text(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }
}  // namespace

void MatcherParameters::validate(int width) const {
  auto fail = [](const std::string& m) { throw Error(m); };
  if (num_disparities < 16 || num_disparities > 256 || num_disparities % 16 != 0) {
    fail("num_disparities must be a multiple of 16 in [16, 256], got " + std::to_string(num_disparities));
  }
  if (min_disparity < 0) fail("min_disparity must be >= 0, got " + std::to_string(min_disparity));
  if (window_size < 1 || window_size % 2 == 0) fail("window_size must be odd and positive, got " + std::to_string(window_size));
  if (uniqueness_ratio < 0 || uniqueness_ratio > 99) {
    fail("uniqueness_ratio must be in [0, 99] percent, got " + std::to_string(uniqueness_ratio));
  }
  if (speckle_window < 0) fail("speckle_window must be >= 0, got " + std::to_string(speckle_window));
  if (speckle_range < 0) fail("speckle_range must be >= 0, got " + std::to_string(speckle_range));
  if (threads < 0) fail("threads must be >= 0, got " + std::to_string(threads));
  if (width > 0 && min_disparity + num_disparities > width) {
    fail("min_disparity + num_disparities = " + std::to_string(min_disparity + num_disparities) +
         " exceeds the image width " + std::to_string(width));
  }
}

void check_pair(cv::Size left, cv::Size right) {
  if (left.empty() || right.empty()) throw Error("stereo pair: empty image (left " + size_text(left) + ", right " + size_text(right) + ")");
  if (left != right) throw Error("stereo pair: left image is " + size_text(left) + " but right image is " + size_text(right));
}

void Matcher::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity) {
  check_pair(left.size(), right.size());
  const auto l = view<const std::uint8_t>(left, "left image");
  const auto r = view<const std::uint8_t>(right, "right image");
  disparity.create(left.size(), CV_16UC1);
  compute(l, r, view<std::uint16_t>(disparity));
}

void Matcher::compute_float(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity) {
  cv::Mat kitti;
  compute(left, right, kitti);
  disparity = disparity_to_float(kitti);
}

cv::Mat disparity_to_float(const cv::Mat& kitti) {
  if (kitti.type() != CV_16UC1) throw Error("disparity_to_float: expected CV_16UC1, got " + cv::typeToString(kitti.type()));
  cv::Mat out;
  kitti.convertTo(out, CV_32F, 1.0 / 256.0);
  return out;
}

std::vector<std::string> matcher_names() { return {"census", "opencv-bm", "opencv-sgbm"}; }

std::unique_ptr<Matcher> make_matcher(std::string_view name, const MatcherParameters& parameters) {
  if (name == "census") return std::make_unique<CensusMatcher>(parameters);
  if (name == "opencv-bm") return std::make_unique<OpenCvBmMatcher>(parameters);
  if (name == "opencv-sgbm") return std::make_unique<OpenCvSgbmMatcher>(parameters);
  throw Error("matcher: unknown backend '" + std::string(name) + "' (census, opencv-bm, opencv-sgbm)");
}

}  // namespace stereo
