#pragma once
// The counters and the latency histogram every transport keeps per endpoint, and their
// snapshot as EndpointStatistics (the endpoints' statistics()).

#include <atomic>
#include <cstdint>

#include "icom/histogram.hpp"
#include "icom/statistics.hpp"

namespace icom::internal {

/// @brief Publish-to-receive latencies of one endpoint, up to 2^36 ns (about 69 s; larger
/// values count in the top bucket): icom::LogHistogram, read as EndpointStatistics' fields.
///
/// Thread-safety: one thread records (the endpoint's), any thread may read a snapshot.
class LatencyHistogram : public LogHistogram<36> {
 public:
  /// Fills the latency fields of `stats` (count, p50, p99, max).
  void snapshot(EndpointStatistics& stats) const noexcept {
    const Percentiles latency = percentiles();
    stats.latency_count = latency.count;
    stats.latency_p50_ns = latency.p50;
    stats.latency_p99_ns = latency.p99;
    stats.latency_max_ns = latency.max;
  }
};

/// @brief The counters every transport keeps per endpoint, and their snapshot.
///
/// Thread-safety: updated by the endpoint's thread, read by snapshot() from any thread.
struct EndpointCounters {
  std::atomic<std::uint64_t> messages{0};
  std::atomic<std::uint64_t> bytes{0};
  std::atomic<std::uint64_t> skipped{0};
  std::atomic<std::uint64_t> dropped{0};
  std::atomic<std::uint64_t> timeouts{0};
  std::atomic<std::uint64_t> would_block{0};
  LatencyHistogram latency;  ///< readers of transports that carry publish_time_ns across

  /// Adds to a counter that only the calling thread updates: a load and a store, not a
  /// locked read-modify-write (the hot path).
  static void add(std::atomic<std::uint64_t>& counter, std::uint64_t amount = 1) noexcept {
    if (amount != 0)
      counter.store(counter.load(std::memory_order_relaxed) + amount, std::memory_order_relaxed);
  }

  EndpointStatistics snapshot() const noexcept {
    EndpointStatistics stats;
    stats.messages = messages.load(std::memory_order_relaxed);
    stats.bytes = bytes.load(std::memory_order_relaxed);
    stats.skipped = skipped.load(std::memory_order_relaxed);
    stats.dropped = dropped.load(std::memory_order_relaxed);
    stats.timeouts = timeouts.load(std::memory_order_relaxed);
    stats.would_block = would_block.load(std::memory_order_relaxed);
    latency.snapshot(stats);
    return stats;
  }
};

}  // namespace icom::internal
