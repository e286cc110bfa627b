#pragma once
/// @file
/// @brief Middlebury-style evaluation of a disparity map against ground truth.

#include <cstddef>

#include <opencv2/core.hpp>

namespace stereo {

/// @brief Error figures, as fractions in [0, 1].
struct Evaluation {
  double bad1 = 0;               ///< |d - gt| > 1 among pixels valid in both
  double bad2 = 0;               ///< |d - gt| > 2 among pixels valid in both
  double density = 0;            ///< valid estimates / valid ground-truth pixels
  double bad2_with_invalid = 0;  ///< (bad-2 pixels + invalid estimates) / valid ground truth
  std::size_t ground_truth_pixels = 0;
  std::size_t valid_pixels = 0;  ///< valid in both
};

/// @brief Compares `disparity` (KITTI CV_16UC1 or CV_32FC1 pixels, 0 = invalid) with
/// `ground_truth` (any single-channel type; disparity = value / gt_scale, 0 = unknown).
/// @throws Error when the sizes differ.
Evaluation evaluate(const cv::Mat& disparity, const cv::Mat& ground_truth, double gt_scale = 1.0);

}  // namespace stereo
