#pragma once
/// @file histogram.hpp
/// @brief The log-linear histogram of durations behind every percentile icom and compage
/// report: the endpoints' receive latencies (EndpointStatistics) and compage's loop timings
/// (compage::DurationHistogram).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace icom {

/// @brief Counts of durations (nanoseconds) in log-linear buckets, in fixed storage (no
/// allocation): exact below 32 ns, then 32 sub-buckets per power of two (a bucket's value is
/// within 1/64, about 1.6%, of every value in it), values from 2^MaxBits ns up in the top
/// bucket; and the exact maximum.
///
/// Thread-safety: one thread records, any thread may read (a record is a few relaxed loads
/// and stores, no locked read-modify-write); reset() and copies as record() (the recording
/// thread, or under the caller's lock). A copy is a snapshot of the counts.
template <unsigned MaxBits>
class LogHistogram {
 public:
  static constexpr unsigned sub_bits = 5;
  static constexpr std::uint64_t sub_count = std::uint64_t{1} << sub_bits;
  static constexpr unsigned max_bits = MaxBits;
  static_assert(max_bits > sub_bits && max_bits <= 64);
  static constexpr std::size_t bucket_count = sub_count + (max_bits - sub_bits) * sub_count;

  LogHistogram() = default;
  LogHistogram(const LogHistogram& other) noexcept { *this = other; }
  LogHistogram& operator=(const LogHistogram& other) noexcept {
    for (std::size_t b = 0; b < bucket_count; ++b)
      buckets_[b].store(other.buckets_[b].load(std::memory_order_relaxed), std::memory_order_relaxed);
    max_.store(other.max_.load(std::memory_order_relaxed), std::memory_order_relaxed);
    return *this;
  }

  /// The bucket of a duration of `ns` nanoseconds.
  static constexpr std::size_t bucket_of(std::uint64_t ns) noexcept {
    if (ns < sub_count) return static_cast<std::size_t>(ns);
    const auto exponent = static_cast<unsigned>(63 - __builtin_clzll(ns));
    if (exponent >= max_bits) return bucket_count - 1;
    const unsigned group = exponent - sub_bits;
    return static_cast<std::size_t>(sub_count + group * sub_count + ((ns >> group) - sub_count));
  }
  /// The value a bucket stands for: the middle of its range.
  static constexpr std::uint64_t value_of(std::size_t bucket) noexcept {
    if (bucket < sub_count) return bucket;
    const auto group = static_cast<unsigned>((bucket - sub_count) / sub_count);
    const std::uint64_t lower = (sub_count + (bucket - sub_count) % sub_count) << group;
    return lower + ((std::uint64_t{1} << group) - 1) / 2;
  }

  /// Records one duration; a negative one (clocks a few ns apart) counts as 0.
  void record(std::int64_t ns) noexcept {
    const std::uint64_t value = ns > 0 ? static_cast<std::uint64_t>(ns) : 0;
    auto& bucket = buckets_[bucket_of(value)];
    bucket.store(bucket.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    if (value > max_.load(std::memory_order_relaxed)) max_.store(value, std::memory_order_relaxed);
  }

  /// The count, the median, the 99th percentile and the maximum of the durations recorded.
  struct Percentiles {
    std::uint64_t count = 0;
    std::uint64_t p50 = 0;  ///< 0 when count is 0
    std::uint64_t p99 = 0;
    std::uint64_t max = 0;
  };
  /// Percentiles by nearest rank: the value of the bucket holding the smallest duration with
  /// at least 50% (99%) of them at or below it, never above the maximum (a bucket's middle may
  /// be). One pass over the buckets.
  Percentiles percentiles() const noexcept {
    Percentiles out;
    for (const auto& bucket : buckets_) out.count += bucket.load(std::memory_order_relaxed);
    out.max = max_.load(std::memory_order_relaxed);
    if (out.count == 0) return out;
    const std::uint64_t rank50 = (out.count + 1) / 2;
    const std::uint64_t rank99 = out.count - out.count / 100;
    std::uint64_t seen = 0;
    bool have50 = false;
    for (std::size_t b = 0; b < bucket_count; ++b) {
      seen += buckets_[b].load(std::memory_order_relaxed);
      if (!have50 && seen >= rank50) {
        out.p50 = value_of(b);
        have50 = true;
      }
      if (seen >= rank99) {
        out.p99 = value_of(b);
        break;
      }
    }
    if (out.p50 > out.max) out.p50 = out.max;
    if (out.p99 > out.max) out.p99 = out.max;
    return out;
  }

  /// Forgets every duration recorded.
  void reset() noexcept {
    for (auto& bucket : buckets_) bucket.store(0, std::memory_order_relaxed);
    max_.store(0, std::memory_order_relaxed);
  }

 private:
  std::array<std::atomic<std::uint64_t>, bucket_count> buckets_{};
  std::atomic<std::uint64_t> max_{0};
};

}  // namespace icom
