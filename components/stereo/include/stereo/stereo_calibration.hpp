#pragma once
/// @file
/// @brief The stereo calibration file: what the calibration tool writes and the rectifier reads.
///
/// Format: an OpenCV FileStorage file (YAML or XML, chosen by the extension) with
///   image_width, image_height : int, the size of the calibrated images
///   K1, D1, K2, D2            : 3x3 intrinsics and distortion (1x4, 1x5, 1x8, ...) per camera
///   R, T                      : rotation (3x3) and translation (3x1) from camera 1 to camera 2
///   R1, R2, P1, P2, Q         : optional rectification (cv::stereoRectify); computed when absent
///   rms                       : optional RMS reprojection error in pixels

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace stereo {

/// @brief Intrinsics, distortion and extrinsics of a stereo pair, plus the rectification.
/// @note A plain value; const access from several threads is safe.
struct StereoCalibration {
  cv::Size image_size;
  cv::Mat K1, D1, K2, D2, R, T;
  cv::Mat R1, R2, P1, P2, Q;  ///< empty until rectify() or load() fills them
  double rms = -1.0;          ///< RMS reprojection error, < 0 if unknown
  std::string source;         ///< file it was loaded from ("" if built in memory)

  /// @brief Fills R1, R2, P1, P2, Q with cv::stereoRectify (CALIB_ZERO_DISPARITY).
  /// @param alpha 0 = only valid pixels, 1 = all source pixels kept.
  void rectify(double alpha = 0.0);
  /// @brief Loads a calibration file. @throws Error naming the file and the missing/bad key.
  static StereoCalibration load(const std::filesystem::path& path);
  /// @brief Loads and checks the size: @throws Error naming the file and both sizes when
  /// image_size differs from `expected`.
  static StereoCalibration load(const std::filesystem::path& path, cv::Size expected);
  /// @brief Writes the file (rectifying first if needed). @throws Error naming the file.
  void save(const std::filesystem::path& path) const;
  /// @brief An ideal rectified pair (identity rotation, no distortion, baseline along x).
  static StereoCalibration ideal(cv::Size size, double focal_px, double baseline);
};

}  // namespace stereo
