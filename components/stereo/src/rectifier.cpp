#include "stereo/rectifier.hpp"

#include <opencv2/calib3d.hpp>

#include "stereo/error.hpp"
#include "stereo/thread_pool.hpp"

namespace stereo {
namespace {
std::string size_text(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

RemapTable make_table(const cv::Mat& K, const cv::Mat& D, const cv::Mat& R, const cv::Mat& P, cv::Size size) {
  cv::Mat mx, my;
  cv::initUndistortRectifyMap(K, D, R, P, size, CV_32FC1, mx, my);
  return RemapTable(mx, my, size);
}
}  // namespace

Rectifier::Rectifier(const StereoCalibration& calibration, int threads, Isa isa)
    : calibration_(calibration), isa_(resolve_isa(isa)), pool_(std::make_unique<ThreadPool>(threads)) {
  if (calibration_.image_size.width <= 0 || calibration_.image_size.height <= 0) {
    throw Error("Rectifier: calibration '" + calibration_.source + "' has no image size");
  }
  if (calibration_.R1.empty() || calibration_.P1.empty() || calibration_.R2.empty() || calibration_.P2.empty()) {
    calibration_.rectify();
  }
  left_ = make_table(calibration_.K1, calibration_.D1, calibration_.R1, calibration_.P1, calibration_.image_size);
  right_ = make_table(calibration_.K2, calibration_.D2, calibration_.R2, calibration_.P2, calibration_.image_size);
}

Rectifier::~Rectifier() = default;
Rectifier::Rectifier(Rectifier&&) noexcept = default;
Rectifier& Rectifier::operator=(Rectifier&&) noexcept = default;

void Rectifier::check_size(cv::Size size) const {
  if (size != calibration_.image_size) {
    const std::string from = calibration_.source.empty() ? "the calibration" : "calibration file '" + calibration_.source + "'";
    throw Error(from + " is for " + size_text(calibration_.image_size) + " images, but the images are " + size_text(size));
  }
}

void Rectifier::rectify_left(ConstGrayView in, GrayView out) const {
  check_size(in.size());
  left_.apply(in, out, isa_, pool_.get());
}

void Rectifier::rectify_right(ConstGrayView in, GrayView out) const {
  check_size(in.size());
  right_.apply(in, out, isa_, pool_.get());
}

void Rectifier::rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_out, cv::Mat& right_out) const {
  const auto l = view<const std::uint8_t>(left, "left image");
  const auto r = view<const std::uint8_t>(right, "right image");
  check_size(left.size());
  check_size(right.size());
  left_out.create(left.size(), CV_8UC1);
  right_out.create(right.size(), CV_8UC1);
  rectify_left(l, view<std::uint8_t>(left_out));
  rectify_right(r, view<std::uint8_t>(right_out));
}

}  // namespace stereo
