#pragma once
/// @file statistics.hpp
/// @brief Timing statistics of a loop: period, execution time, lateness, jitter, overruns.

#include <cstdint>
#include <mutex>
#include <string>

#include <icom/histogram.hpp>

#include "compage/parameter.hpp"

namespace compage {

/// @brief Summary of a series of durations (all in nanoseconds).
struct DurationSummary {
  std::uint64_t count = 0;
  double mean_ns = 0;
  double stddev_ns = 0;
  double p50_ns = 0;
  double p99_ns = 0;
  double max_ns = 0;
};

/// @brief A snapshot of one loop's statistics.
///
/// - `period`: time from the start of one iteration to the start of the next; its standard
///   deviation is the loop's jitter.
/// - `deviation`: |period - nominal period| (periodic loops only): the jitter's distribution,
///   with the histogram's resolution relative to the deviation, not to the period.
/// - `execution`: time spent inside one iteration.
/// - `lateness`: how far after its deadline an iteration started (periodic loops only).
/// - `overruns`: iterations that ended after the next deadline had passed; the loop then
///   skips the missed deadlines instead of bursting to catch up.
struct LoopStatistics {
  std::uint64_t iterations = 0;
  std::uint64_t overruns = 0;
  Duration nominal_period{0};  ///< 0 for free-running loops
  DurationSummary period;
  DurationSummary deviation;
  DurationSummary execution;
  DurationSummary lateness;
};

/// @brief One line, human-readable ("1000 it, period 1.000 ms ±4.1 us, ...").
std::string format_statistics(const LoopStatistics& stats);

/// @brief Allocation-free accumulator of durations: exact mean, deviation and maximum, and
/// percentiles from icom's log-linear histogram (icom::LogHistogram, relative error below
/// 1/64, about 1.6%; values up to 2^64 ns).
///
/// Thread-safety: not thread-safe; LoopRecorder wraps it with a lock.
class DurationHistogram {
 public:
  void add(std::int64_t nanoseconds) noexcept;
  DurationSummary summary() const noexcept;
  void reset() noexcept;

 private:
  icom::LogHistogram<64> buckets_;  // percentiles and the maximum
  std::uint64_t count_ = 0;
  double mean_ = 0;
  double m2_ = 0;  // Welford
};

/// @brief Records the iterations of one loop; the owning thread writes, any thread reads.
///
/// Thread-safety: all members are thread-safe (a short uncontended lock per iteration).
class LoopRecorder {
 public:
  using Clock = std::chrono::steady_clock;
  explicit LoopRecorder(Duration nominal_period = Duration{0}) : nominal_(nominal_period) {}
  /// An iteration started at `start` (deadline `deadline`, or start itself for free loops)
  /// and ended at `end`.
  void record(Clock::time_point deadline, Clock::time_point start, Clock::time_point end) noexcept;
  void count_overrun() noexcept;
  LoopStatistics snapshot() const;

 private:
  mutable std::mutex mutex_;
  Duration nominal_;
  std::uint64_t iterations_ = 0;
  std::uint64_t overruns_ = 0;
  Clock::time_point last_start_{};
  DurationHistogram period_;
  DurationHistogram deviation_;
  DurationHistogram execution_;
  DurationHistogram lateness_;
};

}  // namespace compage
