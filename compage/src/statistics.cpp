#include "compage/statistics.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

namespace compage {

std::size_t DurationHistogram::index_of(std::uint64_t value) noexcept {
  if (value < static_cast<std::uint64_t>(sub_count)) return static_cast<std::size_t>(value);
  const int exponent = 63 - std::countl_zero(value);  // >= sub_bits
  const int shift = exponent - sub_bits;
  const auto mantissa = static_cast<std::size_t>((value >> shift) & (sub_count - 1));
  return static_cast<std::size_t>(sub_count) + static_cast<std::size_t>(shift) * sub_count + mantissa;
}

double DurationHistogram::value_at(std::size_t index) noexcept {
  if (index < static_cast<std::size_t>(sub_count)) return static_cast<double>(index);
  const std::size_t shift = (index - sub_count) / sub_count;
  const std::size_t mantissa = (index - sub_count) % sub_count;
  const double low = std::ldexp(static_cast<double>(sub_count + mantissa), static_cast<int>(shift));
  const double width = std::ldexp(1.0, static_cast<int>(shift));
  return low + width / 2;
}

void DurationHistogram::add(std::int64_t nanoseconds) noexcept {
  const std::int64_t v = std::max<std::int64_t>(nanoseconds, 0);
  const std::size_t index = index_of(static_cast<std::uint64_t>(v));
  if (buckets_[index] != UINT32_MAX) ++buckets_[index];
  ++count_;
  const double x = static_cast<double>(v);
  const double delta = x - mean_;
  mean_ += delta / static_cast<double>(count_);
  m2_ += delta * (x - mean_);
  max_ = std::max(max_, v);
}

double DurationHistogram::quantile(double q) const noexcept {
  if (count_ == 0) return 0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < buckets_.size(); ++i) {
    seen += buckets_[i];
    if (seen >= std::max<std::uint64_t>(rank, 1)) {
      return std::min(value_at(i), static_cast<double>(max_));
    }
  }
  return static_cast<double>(max_);
}

DurationSummary DurationHistogram::summary() const noexcept {
  DurationSummary s;
  s.count = count_;
  if (count_ == 0) return s;
  s.mean_ns = mean_;
  s.stddev_ns = count_ > 1 ? std::sqrt(m2_ / static_cast<double>(count_ - 1)) : 0.0;
  s.p50_ns = quantile(0.50);
  s.p99_ns = quantile(0.99);
  s.max_ns = static_cast<double>(max_);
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
