#include "stereo/opencv_bm_matcher.hpp"

#include "opencv_disparity.hpp"
#include "stereo/error.hpp"

namespace stereo {

OpenCvBmMatcher::OpenCvBmMatcher(const MatcherParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
  if (parameters_.window_size < 5 || parameters_.window_size > 255) {
    throw Error("window_size must be odd in [5, 255] for opencv-bm, got " + std::to_string(parameters_.window_size));
  }
  bm_ = cv::StereoBM::create(parameters_.num_disparities, parameters_.window_size);
  bm_->setMinDisparity(parameters_.min_disparity);
  bm_->setUniquenessRatio(parameters_.uniqueness_ratio);
  bm_->setDisp12MaxDiff(parameters_.lr_tolerance);
  bm_->setSpeckleWindowSize(parameters_.speckle_window);
  bm_->setSpeckleRange(parameters_.speckle_range);
  bm_->setPreFilterType(cv::StereoBM::PREFILTER_XSOBEL);
  bm_->setPreFilterCap(31);
  bm_->setTextureThreshold(10);
}

void OpenCvBmMatcher::compute(ConstGrayView left, ConstGrayView right, Disparity16View disparity) {
  check_pair(left.size(), right.size());
  parameters_.validate(left.width);
  if (disparity.size() != left.size()) throw Error("opencv-bm: the disparity output must have the size of the images");
  if (parameters_.threads > 0) cv::setNumThreads(parameters_.threads);
  bm_->compute(to_mat(left), to_mat(right), raw_);
  detail::opencv_to_kitti(raw_, parameters_.min_disparity, parameters_.subpixel, disparity);
}

}  // namespace stereo
