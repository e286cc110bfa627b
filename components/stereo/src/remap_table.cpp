#include "stereo/remap_table.hpp"

#include <cmath>
#include <string>

#include "kernels/kernels.hpp"
#include "stereo/thread_pool.hpp"

namespace stereo {
namespace {
std::string size_text(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }
}  // namespace

RemapTable::RemapTable(const cv::Mat& map_x, const cv::Mat& map_y, cv::Size source_size)
    : width_(map_x.cols), height_(map_x.rows), source_size_(source_size) {
  if (map_x.type() != CV_32FC1 || map_y.type() != CV_32FC1 || map_x.size() != map_y.size()) {
    throw Error("RemapTable: maps must be two CV_32FC1 images of equal size");
  }
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  xy_.resize(2 * n);
  frac_.resize(n);
  // Quantised like OpenCV's convertMaps(CV_16SC2): 1/32 pixel, rounded; positions far outside
  // the source are clamped to a value that still reads as outside.
  const float limit = 16000.0f;
  for (int y = 0; y < height_; ++y) {
    const float* mx = map_x.ptr<float>(y);
    const float* my = map_y.ptr<float>(y);
    for (int x = 0; x < width_; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
      const float fx = std::isfinite(mx[x]) ? std::clamp(mx[x], -limit, limit) : -limit;
      const float fy = std::isfinite(my[x]) ? std::clamp(my[x], -limit, limit) : -limit;
      const int qx = static_cast<int>(std::lrint(fx * 32.0f));
      const int qy = static_cast<int>(std::lrint(fy * 32.0f));
      xy_[2 * i] = static_cast<std::int16_t>(qx >> 5);
      xy_[2 * i + 1] = static_cast<std::int16_t>(qy >> 5);
      frac_[i] = static_cast<std::uint16_t>(((qy & 31) << 5) | (qx & 31));
    }
  }
}

void RemapTable::apply(ConstGrayView src, GrayView dst, Isa isa, ThreadPool* pool) const {
  if (src.size() != source_size_) {
    throw Error("remap: source image is " + size_text(src.size()) + ", the map expects " + size_text(source_size_));
  }
  if (dst.size() != output_size()) {
    throw Error("remap: output image is " + size_text(dst.size()) + ", the map makes " + size_text(output_size()));
  }
  const auto& k = detail::kernel_table(resolve_isa(isa));
  const int bands = pool ? pool->threads() : 1;
  auto band = [&](int i) {
    const auto [y0, y1] = band_range(height_, bands, i);
    k.remap_rows(xy_.data(), frac_.data(), src, dst, y0, y1);
  };
  if (pool) pool->parallel_for(bands, band);
  else band(0);
}

}  // namespace stereo
