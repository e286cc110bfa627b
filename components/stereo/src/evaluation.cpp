#include "stereo/evaluation.hpp"

#include <cmath>

#include "stereo/error.hpp"

namespace stereo {

Evaluation evaluate(const cv::Mat& disparity, const cv::Mat& ground_truth, double gt_scale) {
  if (disparity.size() != ground_truth.size()) {
    throw Error("evaluate: disparity is " + std::to_string(disparity.cols) + "x" + std::to_string(disparity.rows) +
                " but the ground truth is " + std::to_string(ground_truth.cols) + "x" + std::to_string(ground_truth.rows));
  }
  if (ground_truth.channels() != 1) throw Error("evaluate: the ground truth must have one channel");
  cv::Mat est, gt;
  if (disparity.type() == CV_16UC1) disparity.convertTo(est, CV_32F, 1.0 / 256.0);
  else if (disparity.type() == CV_32FC1) est = disparity;
  else throw Error("evaluate: disparity must be CV_16UC1 (x 256) or CV_32FC1, got " + cv::typeToString(disparity.type()));
  ground_truth.convertTo(gt, CV_32F, 1.0 / gt_scale);
  std::size_t n_gt = 0, n_valid = 0, n_bad1 = 0, n_bad2 = 0;
  for (int y = 0; y < gt.rows; ++y) {
    const float* g = gt.ptr<float>(y);
    const float* e = est.ptr<float>(y);
    for (int x = 0; x < gt.cols; ++x) {
      if (!(g[x] > 0)) continue;
      ++n_gt;
      if (!(e[x] > 0)) continue;
      ++n_valid;
      const float err = std::abs(e[x] - g[x]);
      n_bad1 += err > 1.0f;
      n_bad2 += err > 2.0f;
    }
  }
  Evaluation r;
  r.ground_truth_pixels = n_gt;
  r.valid_pixels = n_valid;
  if (n_valid) {
    r.bad1 = static_cast<double>(n_bad1) / static_cast<double>(n_valid);
    r.bad2 = static_cast<double>(n_bad2) / static_cast<double>(n_valid);
  }
  if (n_gt) {
    r.density = static_cast<double>(n_valid) / static_cast<double>(n_gt);
    r.bad2_with_invalid = static_cast<double>(n_bad2 + (n_gt - n_valid)) / static_cast<double>(n_gt);
  }
  return r;
}

}  // namespace stereo
