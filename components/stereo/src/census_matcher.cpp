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
  // The bands compute the features of each row as it enters their window: no feature image is
  // written and read back (27 MB a frame at 1440x1080).
  detail::CensusBandArgs args;
  args.left_gray = left;
  args.right_gray = right;
  run_bands(args, disparity);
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
  detail::CensusBandArgs args;
  args.left = &left;
  args.right = &right;
  args.right_out = right_disparity;
  run_bands(args, disparity);  // timings_.features = 0: the features were computed before
}

void CensusMatcher::run_bands(detail::CensusBandArgs& args, Disparity16View disparity) {
  const auto t0 = Clock::now();
  const int height = args.height();
  args.min_disparity = parameters_.min_disparity;
  args.num_disparities = parameters_.num_disparities;
  args.window_size = parameters_.window_size;
  args.uniqueness_ratio = parameters_.uniqueness_ratio;
  args.lr_tolerance = parameters_.lr_tolerance;
  args.subpixel = parameters_.subpixel;
  args.cost = cost_;
  args.out = disparity;
  const auto& kernels = detail::kernel_table(isa_);
  // More bands than threads, taken as threads become free: a thread that another process
  // delays (a shared machine) no longer holds up the frame. Each band pays window_size - 1
  // extra rows of raw costs (and features) to start its vertical sums, so bands stay >=
  // kMinBandRows tall.
  constexpr int kBandsPerThread = 3, kMinBandRows = 96;
  const int threads = pool_->threads();
  const int bands = std::min(
      height, threads == 1 ? 1 : std::clamp(height / kMinBandRows, threads, threads * kBandsPerThread));
  const std::size_t slots = static_cast<std::size_t>(std::min(threads, bands));
  if (workspaces_.size() < slots) workspaces_.resize(slots);
  for (auto& ws : workspaces_) ws.feature_ms = 0;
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
    const auto [y0, y1] = band_range(height, bands, i);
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
  double feature_ms = 0;
  for (const auto& ws : workspaces_) feature_ms += ws.feature_ms;
  timings_.features = feature_ms / static_cast<double>(slots);
  timings_.matching = std::max(0.0, ms_since(t0) - timings_.features);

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
