#pragma once
/// @file statistics.hpp
/// @brief Per-endpoint counters and receive latency for introspection.

#include <cstdint>

namespace icom {

/// @brief A snapshot of one endpoint's counters since it was created.
///
/// - writers: `messages`/`bytes` published, `dropped` = queued messages pushed out unread
///   (keep_latest) or replies whose requester was gone, `timeouts` = loans/publishes that
///   timed out, `would_block` = keep_latest loans refused because every slot was held.
/// - readers: `messages`/`bytes` received, `skipped` = messages a keep_latest subscriber
///   never saw because a newer one was there, `timeouts` = receives that timed out.
/// - readers (subscriber, puller, replier for requests, requester for replies) over inproc
///   and shm: the latency from publish to receive (CLOCK_MONOTONIC, comparable across the
///   processes of one host) of every message received (busy-poll readers: one in 8; none
///   where the writer or the reader has TopicOptions::timestamps off), as `latency_count` samples with
///   percentiles from a log-linear histogram (32 sub-buckets per power of two: within 1.6%
///   of the true value, exact below 32 ns; values from 2^36 ns, about 69 s, up count in the
///   top bucket) and the exact maximum. Over DDS the same, measured from the writer's DDS
///   source timestamp (CLOCK_REALTIME): exact within a host, across hosts as good as their
///   clock synchronisation (samples that seem to come from the future are not recorded).
///   Zero for writers.
///
/// Thread-safety: a plain value.
struct EndpointStatistics {
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;
  std::uint64_t skipped = 0;
  std::uint64_t dropped = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t would_block = 0;
  std::uint64_t latency_count = 0;   ///< messages whose publish-to-receive latency was recorded
  std::uint64_t latency_p50_ns = 0;  ///< median latency, nanoseconds (0 when latency_count is 0)
  std::uint64_t latency_p99_ns = 0;  ///< 99th percentile, nanoseconds
  std::uint64_t latency_max_ns = 0;  ///< largest latency recorded, nanoseconds
};

}  // namespace icom
