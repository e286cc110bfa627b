#pragma once
/// @file
/// @brief The `opencv-bm` backend (cv::StereoBM), for comparison.

#include <opencv2/calib3d.hpp>

#include "stereo/matcher.hpp"

namespace stereo {

/// @brief cv::StereoBM behind the Matcher interface (prefilter xsobel, texture threshold 10).
/// OpenCV's thread count is global: compute() calls cv::setNumThreads(threads) when threads > 0.
/// @note compute() may be called from one thread at a time per instance.
class OpenCvBmMatcher final : public Matcher {
 public:
  explicit OpenCvBmMatcher(const MatcherParameters& parameters = {});
  std::string_view name() const override { return "opencv-bm"; }
  const MatcherParameters& parameters() const override { return parameters_; }
  using Matcher::compute;
  void compute(ConstGrayView left, ConstGrayView right, Disparity16View disparity) override;

 private:
  MatcherParameters parameters_;
  cv::Ptr<cv::StereoBM> bm_;
  cv::Mat raw_;
};

}  // namespace stereo
