#pragma once
/// @file
/// @brief Inverse mapping with bilinear interpolation from precomputed fixed-point maps.

#include <cstdint>
#include <vector>

#include "stereo/image_view.hpp"
#include "stereo/isa.hpp"

namespace stereo {

class ThreadPool;

/// @brief A fixed-point inverse map: for every output pixel the integer source position
/// (int16 x, y) and 5-bit fractions (like OpenCV's CV_16SC2 maps with INTER_BITS = 5).
/// apply() interpolates bilinearly with weights (32-fx)(32-fy) ... summing to 1024 and
/// rounds; source pixels outside the image count as 0 (cv::BORDER_CONSTANT). Agrees with
/// cv::remap(INTER_LINEAR, BORDER_CONSTANT) on the same float maps within +-1 gray level.
/// @note Immutable after construction: apply() may run concurrently from several threads.
class RemapTable {
 public:
  RemapTable() = default;
  /// @brief From float maps (CV_32FC1 x and y, as cv::initUndistortRectifyMap makes them).
  /// @param source_size size of the images the maps read from.
  /// @throws Error when the maps are not CV_32FC1 of equal size.
  RemapTable(const cv::Mat& map_x, const cv::Mat& map_y, cv::Size source_size);

  cv::Size output_size() const { return {width_, height_}; }
  cv::Size source_size() const { return source_size_; }
  bool empty() const { return xy_.empty(); }

  /// @brief dst(x, y) = src(map(x, y)), bilinear. Rows are split over `pool` when given.
  /// @throws Error when src or dst has the wrong size.
  void apply(ConstGrayView src, GrayView dst, Isa isa = Isa::automatic, ThreadPool* pool = nullptr) const;

 private:
  int width_ = 0;
  int height_ = 0;
  cv::Size source_size_;
  std::vector<std::int16_t> xy_;      // x, y per output pixel
  std::vector<std::uint16_t> frac_;   // fy << 5 | fx
};

}  // namespace stereo
