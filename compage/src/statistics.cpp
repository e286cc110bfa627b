#include "compage/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

namespace compage {

void DurationHistogram::add(std::int64_t nanoseconds) noexcept {
  const std::int64_t v = std::max<std::int64_t>(nanoseconds, 0);
  buckets_.record(v);
  ++count_;
  const double x = static_cast<double>(v);
  const double delta = x - mean_;
  mean_ += delta / static_cast<double>(count_);
  m2_ += delta * (x - mean_);
}

void DurationHistogram::reset() noexcept {
  buckets_.reset();
  count_ = 0;
  mean_ = 0;
  m2_ = 0;
}

DurationSummary DurationHistogram::summary() const noexcept {
  DurationSummary s;
  s.count = count_;
  if (count_ == 0) return s;
  const auto percentiles = buckets_.percentiles();
  s.mean_ns = mean_;
  s.stddev_ns = count_ > 1 ? std::sqrt(m2_ / static_cast<double>(count_ - 1)) : 0.0;
  s.p50_ns = static_cast<double>(percentiles.p50);
  s.p99_ns = static_cast<double>(percentiles.p99);
  s.max_ns = static_cast<double>(percentiles.max);
  return s;
}

void LoopRecorder::record(Clock::time_point deadline, Clock::time_point start, Clock::time_point end) noexcept {
  const std::scoped_lock lock(mutex_);
  if (iterations_ > 0) {
    const std::int64_t period = (start - last_start_).count();
    period_.add(period);
    if (nominal_.count() > 0) deviation_.add(std::abs(period - nominal_.count()));
  }
  execution_.add((end - start).count());
  if (nominal_.count() > 0) lateness_.add((start - deadline).count());
  last_start_ = start;
  ++iterations_;
}

void LoopRecorder::count_overrun() noexcept {
  const std::scoped_lock lock(mutex_);
  ++overruns_;
}

LoopStatistics LoopRecorder::snapshot() const {
  const std::scoped_lock lock(mutex_);
  LoopStatistics s;
  s.iterations = iterations_;
  s.overruns = overruns_;
  s.nominal_period = nominal_;
  s.period = period_.summary();
  s.deviation = deviation_.summary();
  s.execution = execution_.summary();
  s.lateness = lateness_.summary();
  return s;
}

namespace {
std::string human(double ns) {
  if (ns < 1e3) return fmt::format("{:.0f} ns", ns);
  if (ns < 1e6) return fmt::format("{:.1f} us", ns / 1e3);
  if (ns < 1e9) return fmt::format("{:.3f} ms", ns / 1e6);
  return fmt::format("{:.3f} s", ns / 1e9);
}
}  // namespace

std::string format_statistics(const LoopStatistics& s) {
  if (s.iterations == 0) return "no iterations";
  std::string out = fmt::format("{} iterations", s.iterations);
  if (s.period.count > 0) {
    out += fmt::format(", period mean {} max {}, jitter (sd) {}", human(s.period.mean_ns), human(s.period.max_ns),
                       human(s.period.stddev_ns));
    if (s.deviation.count > 0) {
      out += fmt::format(", |period - nominal| p50 {} p99 {}", human(s.deviation.p50_ns), human(s.deviation.p99_ns));
    }
  }
  out += fmt::format(", exec mean {} p99 {} max {}", human(s.execution.mean_ns), human(s.execution.p99_ns),
                     human(s.execution.max_ns));
  if (s.nominal_period.count() > 0) {
    out += fmt::format(", late p99 {}, overruns {}", human(s.lateness.p99_ns), s.overruns);
  }
  return out;
}

}  // namespace compage
