#pragma once
/// @file
/// @brief The stereo matching interface, its shared parameters, and the backend factory.
///
/// Disparity output: CV_16UC1 (Disparity16View) in the KITTI convention, value = disparity x
/// 256 and 0 = invalid (so a disparity <= 0 cannot be represented and reads as invalid).

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "stereo/image_view.hpp"

namespace stereo {

/// @brief Parameters every backend understands (names after cv::StereoSGBM where they exist).
struct MatcherParameters {
  int min_disparity = 0;      ///< smallest disparity searched (>= 0 for the census backend)
  int num_disparities = 128;  ///< count searched, a multiple of 16 in [16, 256]
  int window_size = 9;        ///< odd side of the square aggregation window / block
  int uniqueness_ratio = 10;  ///< percent; best must beat any other (|d - best| > 1) by it; 0 = off
  int lr_tolerance = 1;       ///< max |d_left - d_right| of the consistency check; < 0 = off
  int speckle_window = 0;     ///< max size (pixels) of a region removed as speckle; 0 = off
  int speckle_range = 2;      ///< max disparity step (pixels) inside one region
  bool subpixel = true;       ///< parabola refinement (census), 1/16 steps of OpenCV otherwise
  int threads = 0;            ///< 0 = all cores

  /// @brief Throws Error naming the parameter when a value is out of range for an image
  /// `width` pixels wide (width <= 0: skip the width checks).
  void validate(int width = 0) const;
};

/// @brief A stereo matcher backend.
/// @note compute() is not reentrant: call it from one thread at a time per instance; separate
/// instances are independent.
class Matcher {
 public:
  virtual ~Matcher() = default;
  /// @brief The name it is selected by ("census", "opencv-bm", "opencv-sgbm").
  virtual std::string_view name() const = 0;
  virtual const MatcherParameters& parameters() const = 0;
  /// @brief Disparity of the rectified pair, in the left image's geometry.
  /// @throws Error when sizes differ or the parameters do not fit the image.
  virtual void compute(ConstGrayView left, ConstGrayView right, Disparity16View disparity) = 0;
  /// @brief cv::Mat form: CV_8UC1 inputs; `disparity` becomes CV_16UC1 of the same size.
  void compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity);
  /// @brief Float form: CV_32FC1 disparity in pixels, 0 = invalid.
  void compute_float(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity);
};

/// @brief Builds a backend by name. @throws Error listing the known names.
std::unique_ptr<Matcher> make_matcher(std::string_view name, const MatcherParameters& parameters = {});
/// @brief "census", "opencv-bm", "opencv-sgbm".
std::vector<std::string> matcher_names();

/// @brief Checks two images have the same non-empty size. @throws Error with both sizes.
void check_pair(cv::Size left, cv::Size right);
/// @brief KITTI CV_16UC1 -> CV_32FC1 pixels (0 stays 0 = invalid).
cv::Mat disparity_to_float(const cv::Mat& kitti);

}  // namespace stereo
