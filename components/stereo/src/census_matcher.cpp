#include "stereo/census_matcher.hpp"

#include <algorithm>
#include <chrono>
#include <mutex>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "kernels/kernels.hpp"
#include "stereo/error.hpp"
#include "stereo/thread_pool.hpp"

namespace stereo {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

}  // namespace

CensusMatcher::CensusMatcher(const MatcherParameters& parameters, const CensusCost& cost, Isa isa)
    : parameters_(parameters),
      cost_(cost),
      isa_(resolve_isa(isa)),
      pool_(std::make_unique<ThreadPool>(parameters.threads)) {
  parameters_.validate();
  auto fail = [](const std::string& m) { throw Error(m); };
  for (auto [v, name] : {std::pair{cost_.census_weight, "census_weight"},
                         {cost_.intensity_weight, "intensity_weight"},
                         {cost_.intensity_cap, "intensity_cap"},
                         {cost_.gradient_weight, "gradient_weight"},
                         {cost_.gradient_cap, "gradient_cap"}}) {
    if (v < 0) fail(std::string(name) + " must be >= 0, got " + std::to_string(v));
  }
  for (auto [v, name] : {std::pair{cost_.intensity_cap, "intensity_cap"}, {cost_.gradient_cap, "gradient_cap"}}) {
    if (v > 63) fail(std::string(name) + " must be <= 63 (the cost tables have 64 entries), got " + std::to_string(v));
  }
  if (cost_.cost_cap() <= 0 || cost_.cost_cap() > 255) {
    fail(
        "census cost: census_weight * 24 + intensity_weight * intensity_cap + gradient_weight * gradient_cap "
        "must be in "
        "[1, 255], got " +
        std::to_string(cost_.cost_cap()));
  }
  const long long area = static_cast<long long>(parameters_.window_size) * parameters_.window_size;
  if (parameters_.window_size < 3 || area * cost_.cost_cap() >= 65535) {
    fail("window_size " + std::to_string(parameters_.window_size) +
         " must be >= 3 and window_size^2 * cost cap (" + std::to_string(cost_.cost_cap()) +
         ") below 65535 (16-bit sums)");
  }
}

CensusMatcher::~CensusMatcher() = default;

void CensusMatcher::compute_features(ConstGrayView gray, FeatureImage& out) {
  stereo::compute_features(gray, out, isa_, pool_.get());
}

void CensusMatcher::compute(ConstGrayView left, ConstGrayView right, Disparity16View disparity) {
  check_pair(left.size(), right.size());
  parameters_.validate(left.width);
  if (disparity.size() != left.size())
    throw Error("census: the disparity output must have the size of the images");
  const auto t0 = Clock::now();
  // Both images in one parallel_for, in more bands than threads (one wait per frame, and a
  // delayed thread's rows are taken over by the other).
  left_features_.resize(left.width, left.height);
  right_features_.resize(right.width, right.height);
  const auto& kernels = detail::kernel_table(isa_);
  const int bands = pool_->threads() == 1 ? 1 : std::min(left.height, pool_->threads() * 4);
  pool_->parallel_for(2 * bands, [&](int i) {
    const auto [y0, y1] = band_range(left.height, bands, i % bands);
    if (i < bands)
      kernels.feature_rows(left, left_features_, y0, y1);
    else
      kernels.feature_rows(right, right_features_, y0, y1);
  });
  timings_.features = ms_since(t0);
  match(left_features_, right_features_, disparity);
}

void CensusMatcher::match(const FeatureImage& left, const FeatureImage& right, Disparity16View disparity,
                          ImageView<std::int16_t> right_disparity) {
  if (left.width != right.width || left.height != right.height) {
    check_pair({left.width, left.height}, {right.width, right.height});
  }
  parameters_.validate(left.width);
  if (disparity.size() != cv::Size(left.width, left.height) ||
      (!right_disparity.empty() && right_disparity.size() != disparity.size())) {
    throw Error("census: the disparity outputs must have the size of the images");
  }
  const auto t0 = Clock::now();
  detail::CensusBandArgs args;
  args.left = &left;
  args.right = &right;
  args.min_disparity = parameters_.min_disparity;
  args.num_disparities = parameters_.num_disparities;
  args.window_size = parameters_.window_size;
  args.uniqueness_ratio = parameters_.uniqueness_ratio;
  args.lr_tolerance = parameters_.lr_tolerance;
  args.subpixel = parameters_.subpixel;
  args.cost = cost_;
  args.out = disparity;
  args.right_out = right_disparity;
  const auto& kernels = detail::kernel_table(isa_);
  // More bands than threads, taken as threads become free: a thread that another process
  // delays (a shared machine) no longer holds up the frame. Each band pays window_size - 1
  // extra rows of raw costs to start its vertical sums, so bands stay >= kMinBandRows tall.
  constexpr int kBandsPerThread = 3, kMinBandRows = 96;
  const int threads = pool_->threads();
  const int bands =
      std::min(left.height,
               threads == 1 ? 1 : std::clamp(left.height / kMinBandRows, threads, threads * kBandsPerThread));
  const std::size_t slots = static_cast<std::size_t>(std::min(threads, bands));
  if (workspaces_.size() < slots) workspaces_.resize(slots);
  // A workspace per running band (not per band), so the scratch memory stays warm in cache.
  std::vector<bool> in_use(slots, false);
  std::mutex in_use_mutex;
  pool_->parallel_for(bands, [&](int i) {
    std::size_t k = 0;
    {
      std::lock_guard lock(in_use_mutex);
      while (in_use[k]) ++k;
      in_use[k] = true;
    }
    const auto [y0, y1] = band_range(left.height, bands, i);
    try {
      kernels.census_band(args, y0, y1, workspaces_[k]);
    } catch (...) {
      std::lock_guard lock(in_use_mutex);
      in_use[k] = false;
      throw;
    }
    std::lock_guard lock(in_use_mutex);
    in_use[k] = false;
  });
  timings_.matching = ms_since(t0);

  const auto t1 = Clock::now();
  if (parameters_.speckle_window > 0) {
    // cv::filterSpeckles works on 16-bit signed disparities; ours are x 256, OpenCV's x 16.
    cv::Mat out = to_mat(disparity);
    cv::Mat d16;
    out.convertTo(d16, CV_16S, 1.0 / 16.0);
    cv::filterSpeckles(d16, 0, parameters_.speckle_window, parameters_.speckle_range * 16, speckle_buffer_);
    out.setTo(0, d16 == 0);
  }
  timings_.speckle = ms_since(t1);
}

}  // namespace stereo
