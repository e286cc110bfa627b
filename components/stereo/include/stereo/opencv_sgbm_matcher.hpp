#pragma once
/// @file
/// @brief The `opencv-sgbm` backend (cv::StereoSGBM, MODE_SGBM_3WAY), for comparison.

#include <opencv2/calib3d.hpp>

#include "stereo/matcher.hpp"

namespace stereo {

/// @brief cv::StereoSGBM in MODE_SGBM_3WAY with P1 = 8 w^2, P2 = 32 w^2 (OpenCV's sample values).
/// OpenCV's thread count is global: compute() calls cv::setNumThreads(threads) when threads > 0.
/// @note compute() may be called from one thread at a time per instance.
class OpenCvSgbmMatcher final : public Matcher {
 public:
  explicit OpenCvSgbmMatcher(const MatcherParameters& parameters = {});
  std::string_view name() const override { return "opencv-sgbm"; }
  const MatcherParameters& parameters() const override { return parameters_; }
  using Matcher::compute;
  void compute(ConstGrayView left, ConstGrayView right, Disparity16View disparity) override;

 private:
  MatcherParameters parameters_;
  cv::Ptr<cv::StereoSGBM> sgbm_;
  cv::Mat raw_;
};

}  // namespace stereo
