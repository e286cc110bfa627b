#pragma once
/// @file
/// @brief The `census` backend: our own vectorised, multi-threaded matcher.
///
/// Cost of matching left pixel x with right pixel x - d (per pixel, an integer <= 255):
///   c = census_weight * hamming(census_L, census_R)
///     + intensity_weight * min(|I_L - I_R|, intensity_cap)
///     + gradient_weight * min(|Gx_L - Gx_R| + |Gy_L - Gy_R|, gradient_cap)
/// and c = cost_cap (the largest c the weights allow) where x - d falls outside the image.
/// The gradients are signed bytes (features.hpp), the caps at most 63: raw costs are computed as
/// bytes, 64 pixels per AVX-512 operation, each weighted term read from a 64-entry table.
/// The costs are summed over a window_size^2 box (incremental vertical and horizontal running
/// sums, O(1) per pixel and disparity; rows/columns beyond the border replicate the edge).
/// Left->right winner-take-all takes the smallest aggregated cost (smallest d on ties);
/// right->left takes, for right pixel xr, the smallest cost over d of the same volume at
/// (xr + d, d). Then: uniqueness (OpenCV's rule), LR check, parabola subpixel, speckle filter
/// (cv::filterSpeckles). The whole volume is never stored: rows are processed in bands (more
/// bands than threads, taken as threads become free) and each band keeps window_size rows of
/// raw costs (bytes) and one row of column sums per disparity.

#include <memory>
#include <vector>

#include "stereo/features.hpp"
#include "stereo/isa.hpp"
#include "stereo/matcher.hpp"

namespace stereo {

class ThreadPool;
namespace detail {
struct CensusWorkspace;
struct CensusBandArgs;
}

/// @brief Weights of the census cost (see the file comment).
struct CensusCost {
  // Defaults chosen on Middlebury Aloe (docs/benchmarks.md): cost cap 80.
  int census_weight = 2;
  int intensity_weight = 0;
  int intensity_cap = 32;   ///< at most 63
  int gradient_weight = 1;
  int gradient_cap = 32;    ///< at most 63

  /// @brief The largest per-pixel cost these weights produce.
  int cost_cap() const {
    return census_weight * 24 + intensity_weight * intensity_cap + gradient_weight * gradient_cap;
  }
};

/// @brief Timings of the last compute(), in milliseconds.
/// compute() computes the features row by row inside the matching bands (no feature image
/// is written or read back): `features` is the bands' time on them (summed over the threads,
/// divided by their number), `matching` the rest of the bands' wall time. After match(),
/// `features` is 0 (they were computed before).
struct CensusTimings {
  double features = 0;  ///< both images
  double matching = 0;  ///< costs, aggregation, both WTAs, uniqueness, LR check, subpixel
  double speckle = 0;
};

/// @brief The census backend.
/// @note compute() and match() may be called from one thread at a time per instance.
class CensusMatcher final : public Matcher {
 public:
  /// @throws Error naming the parameter when a value is out of range.
  explicit CensusMatcher(const MatcherParameters& parameters = {}, const CensusCost& cost = {},
                         Isa isa = Isa::automatic);
  ~CensusMatcher() override;

  std::string_view name() const override { return "census"; }
  const MatcherParameters& parameters() const override { return parameters_; }
  const CensusCost& cost() const { return cost_; }
  Isa isa() const { return isa_; }

  using Matcher::compute;
  void compute(ConstGrayView left, ConstGrayView right, Disparity16View disparity) override;
  /// @brief The matching stage alone, on features computed before (e.g. by another stage).
  /// @param right_disparity optional: the right->left integer disparities (-1 = none), CV_16S
  /// layout, before the LR check.
  void match(const FeatureImage& left, const FeatureImage& right, Disparity16View disparity,
             ImageView<std::int16_t> right_disparity = {});
  /// @brief The feature stage alone, on this matcher's threads.
  void compute_features(ConstGrayView gray, FeatureImage& out);
  const CensusTimings& timings() const { return timings_; }

 private:
  void run_bands(detail::CensusBandArgs& args, Disparity16View disparity);

  MatcherParameters parameters_;
  CensusCost cost_;
  Isa isa_;
  std::unique_ptr<ThreadPool> pool_;
  std::vector<detail::CensusWorkspace> workspaces_;  // one per band, kept between frames
  cv::Mat speckle_buffer_;
  CensusTimings timings_;
};

}  // namespace stereo
