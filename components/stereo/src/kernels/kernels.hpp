#pragma once
// Private: the kernels compiled once per ISA (kernels_<isa>.cpp include kernels.inc with
// different compiler flags) and the table that dispatches to them.

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>

#include "stereo/census_matcher.hpp"
#include "stereo/demosaic.hpp"
#include "stereo/features.hpp"
#include "stereo/image_view.hpp"
#include "stereo/isa.hpp"

namespace stereo::detail {

/// 64-byte aligned, uninitialised, growable scratch memory.
template <typename T>
class AlignedBuffer {
 public:
  T* data() { return data_.get(); }
  std::size_t size() const { return size_; }
  T* reserve(std::size_t n) {
    if (n > size_) {
      const std::size_t bytes = (n * sizeof(T) + 63) / 64 * 64;
      data_.reset(static_cast<T*>(std::aligned_alloc(64, bytes)));
      if (!data_) throw std::bad_alloc();
      size_ = n;
    }
    return data_.get();
  }

 private:
  struct Free {
    void operator()(T* p) const { std::free(p); }
  };
  std::unique_ptr<T, Free> data_;
  std::size_t size_ = 0;
};

/// Scratch memory of one band of the census matcher, kept between frames.
struct CensusWorkspace {
  AlignedBuffer<std::uint8_t> ring;           // window rows of raw costs, 8-bit
  AlignedBuffer<std::uint16_t> vertical;      // column sums, padded rows per disparity
  AlignedBuffer<std::uint8_t> right_rows;     // left and right features of one row, 6 byte planes each
  AlignedBuffer<std::uint16_t> lane_scratch;  // WTA state, aggregated costs of a disparity group
  AlignedBuffer<std::int16_t> right_disparity;  // one row
  AlignedBuffer<std::uint8_t> gray_rows;        // 5 padded gray rows (features computed in the band)
  double feature_ms = 0;                        // time spent computing feature rows, this frame
};

struct CensusBandArgs {
  // The features: computed before (left, right) or, where those are null, row by row in the
  // bands from the gray images.
  const FeatureImage* left = nullptr;
  const FeatureImage* right = nullptr;
  ConstGrayView left_gray, right_gray;
  int width() const { return left ? left->width : left_gray.width; }
  int height() const { return left ? left->height : left_gray.height; }
  int min_disparity = 0;
  int num_disparities = 0;
  int window_size = 0;
  int uniqueness_ratio = 0;
  int lr_tolerance = 0;
  bool subpixel = false;
  CensusCost cost;
  Disparity16View out;
  ImageView<std::int16_t> right_out;  // may be empty
};

struct KernelTable {
  void (*gray_lightness_rows)(ConstGrayView bayer, BayerPattern pattern, GrayView out, int y0, int y1);
  void (*bgr_rows)(ConstGrayView bayer, BayerPattern pattern, BgrView out, int y0, int y1);
  void (*feature_rows)(ConstGrayView gray, FeatureImage& out, int y0, int y1);
  void (*remap_rows)(const std::int16_t* xy, const std::uint16_t* frac, ConstGrayView src, GrayView dst, int y0,
                     int y1);
  void (*census_band)(const CensusBandArgs& args, int y0, int y1, CensusWorkspace& ws);
};

/// The table of a resolved ISA (not automatic).
const KernelTable& kernel_table(Isa isa);

namespace scalar { extern const KernelTable table; }
namespace avx2 { extern const KernelTable table; }
namespace avx512 { extern const KernelTable table; }
namespace avx512_bitalg { extern const KernelTable table; }

}  // namespace stereo::detail
