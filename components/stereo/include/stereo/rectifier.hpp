#pragma once
/// @file
/// @brief Lens-distortion correction and rectification of a stereo pair by inverse mapping.

#include <memory>

#include "stereo/remap_table.hpp"
#include "stereo/stereo_calibration.hpp"

namespace stereo {

/// @brief Rectifies left and right images with maps computed once at construction
/// (cv::initUndistortRectifyMap) and applied by RemapTable (fixed point, vectorised,
/// multi-threaded by row bands).
/// @note rectify_*() may be called from one thread at a time per Rectifier (the thread pool
/// is shared); build one Rectifier per thread for concurrent use.
class Rectifier {
 public:
  /// @param threads threads of the remap (0 = all cores).
  explicit Rectifier(const StereoCalibration& calibration, int threads = 0, Isa isa = Isa::automatic);
  ~Rectifier();
  Rectifier(Rectifier&&) noexcept;
  Rectifier& operator=(Rectifier&&) noexcept;

  const StereoCalibration& calibration() const { return calibration_; }
  cv::Size image_size() const { return calibration_.image_size; }
  /// @brief Throws Error naming the calibration file and both sizes when `size` differs.
  void check_size(cv::Size size) const;

  void rectify_left(ConstGrayView in, GrayView out) const;
  void rectify_right(ConstGrayView in, GrayView out) const;
  /// @brief cv::Mat form: both images, CV_8UC1, outputs allocated as needed.
  void rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_out, cv::Mat& right_out) const;

  const RemapTable& left_map() const { return left_; }
  const RemapTable& right_map() const { return right_; }

 private:
  StereoCalibration calibration_;
  RemapTable left_, right_;
  Isa isa_;
  std::unique_ptr<ThreadPool> pool_;
};

}  // namespace stereo
