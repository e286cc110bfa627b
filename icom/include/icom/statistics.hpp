#pragma once
/// @file statistics.hpp
/// @brief Per-endpoint counters for introspection.

#include <cstdint>

namespace icom {

/// @brief A snapshot of one endpoint's counters since it was created.
///
/// - writers: `messages`/`bytes` published, `dropped` = queued messages pushed out unread
///   (keep_latest) or replies whose requester was gone, `timeouts` = loans/publishes that
///   timed out, `would_block` = keep_latest loans refused because every slot was held.
/// - readers: `messages`/`bytes` received, `skipped` = messages a keep_latest subscriber
///   never saw because a newer one was there, `timeouts` = receives that timed out.
struct EndpointStatistics {
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;
  std::uint64_t skipped = 0;
  std::uint64_t dropped = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t would_block = 0;
};

}  // namespace icom
