#pragma once
// Private: conversion of OpenCV's disparity (CV_16S, x 16, invalid < min_disparity * 16) to ours.

#include <opencv2/core.hpp>

#include "stereo/image_view.hpp"

namespace stereo::detail {

inline void opencv_to_kitti(const cv::Mat& raw, int min_disparity, bool subpixel, Disparity16View out) {
  for (int y = 0; y < raw.rows; ++y) {
    const auto* in = raw.ptr<std::int16_t>(y);
    std::uint16_t* o = out.row(y);
    for (int x = 0; x < raw.cols; ++x) {
      const int v = in[x];
      if (v < min_disparity * 16 || v <= 0) {
        o[x] = 0;
      } else {
        o[x] = static_cast<std::uint16_t>(subpixel ? v * 16 : ((v + 8) >> 4) * 256);
      }
    }
  }
}

}  // namespace stereo::detail
