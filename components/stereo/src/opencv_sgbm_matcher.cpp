#include "stereo/opencv_sgbm_matcher.hpp"

#include "opencv_disparity.hpp"
#include "stereo/error.hpp"

namespace stereo {

OpenCvSgbmMatcher::OpenCvSgbmMatcher(const MatcherParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
  const int w2 = parameters_.window_size * parameters_.window_size;
  sgbm_ = cv::StereoSGBM::create(parameters_.min_disparity, parameters_.num_disparities, parameters_.window_size, 8 * w2,
                                 32 * w2, parameters_.lr_tolerance, 63, parameters_.uniqueness_ratio,
                                 parameters_.speckle_window, parameters_.speckle_range, cv::StereoSGBM::MODE_SGBM_3WAY);
}

void OpenCvSgbmMatcher::compute(ConstGrayView left, ConstGrayView right, Disparity16View disparity) {
  check_pair(left.size(), right.size());
  parameters_.validate(left.width);
  if (disparity.size() != left.size()) throw Error("opencv-sgbm: the disparity output must have the size of the images");
  if (parameters_.threads > 0) cv::setNumThreads(parameters_.threads);
  sgbm_->compute(to_mat(left), to_mat(right), raw_);
  detail::opencv_to_kitti(raw_, parameters_.min_disparity, parameters_.subpixel, disparity);
}

}  // namespace stereo
