#pragma once
/// @file pair_writer.hpp
/// @brief Writes a decoded left/right pair (CV_8UC1 or CV_8UC3) into a pair frame's payload
/// in the frame's format, converting in place where the format needs it.

#include <span>

#include <opencv2/imgproc.hpp>

#include "pair_source.hpp"

namespace stereo::pipeline {

/// @brief Converts `image` (gray or BGR) into `out` (one image of the payload) as `format`.
/// cv::cvtColor and copyTo write into the Mat header over `out` (no reallocation: same
/// size and type), so the only pixel pass is the conversion itself.
inline void write_image(const cv::Mat& image, PairFormat format, BayerPattern pattern, std::span<std::byte> out) {
  const cv::Size size = image.size();
  switch (format) {
    case PairFormat::gray: {
      cv::Mat dst(size, CV_8UC1, out.data());
      if (image.channels() == 1) image.copyTo(dst);
      else cv::cvtColor(image, dst, cv::COLOR_BGR2GRAY);
      break;
    }
    case PairFormat::bgr: {
      cv::Mat dst(size, CV_8UC3, out.data());
      if (image.channels() == 3) image.copyTo(dst);
      else cv::cvtColor(image, dst, cv::COLOR_GRAY2BGR);
      break;
    }
    case PairFormat::bayer: {
      cv::Mat bgr = image;
      if (image.channels() == 1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
      mosaic_bayer(bgr, pattern).copyTo(cv::Mat(size, CV_8UC1, out.data()));
      break;
    }
  }
}

/// @brief The geometry of pair frames of `size` in `format`.
inline FrameGeometry pair_geometry(cv::Size size, PairFormat format, BayerPattern pattern) {
  FrameGeometry g;
  g.width = size.width;
  g.height = size.height;
  g.stride = static_cast<std::uint32_t>(size.width * (format == PairFormat::bgr ? 3 : 1));
  g.pixel_format = pair_pixel_format(format, pattern);
  g.user_tag = make_tag(FrameKind::pair);
  g.payload_size = 2 * static_cast<std::size_t>(g.stride) * static_cast<std::size_t>(size.height);
  return g;
}

}  // namespace stereo::pipeline
