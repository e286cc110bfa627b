#pragma once
/// @file endpoint_monitor.hpp
/// @brief EndpointMonitor: reads an endpoint's counters from another thread, without owning it.

#include <memory>
#include <utility>

#include "icom/internal/topic_transport.hpp"
#include "icom/statistics.hpp"
#include "icom/topic_options.hpp"

namespace icom {

/// @brief A weak handle on one endpoint, for introspection (compage's `status`): its options
/// and statistics while it exists, nothing after it is destroyed. Obtained from any endpoint
/// with `monitor()`.
///
/// Thread-safety: all members are thread-safe and may run concurrently with the endpoint's
/// own thread.
class EndpointMonitor {
 public:
  EndpointMonitor() noexcept = default;
  explicit EndpointMonitor(const std::shared_ptr<internal::TopicTransport>& transport) noexcept
      : transport_(transport), options_(transport ? transport->options() : TopicOptions{}) {}

  /// The options the endpoint was opened with (transport resolved); kept after it is gone.
  const TopicOptions& options() const noexcept { return options_; }
  /// True while the endpoint exists.
  bool alive() const noexcept { return !transport_.expired(); }
  /// Its counters; all zero once it is gone.
  EndpointStatistics statistics() const noexcept {
    const auto transport = transport_.lock();
    return transport ? transport->statistics() : EndpointStatistics{};
  }

 private:
  std::weak_ptr<internal::TopicTransport> transport_;
  TopicOptions options_;
};

}  // namespace icom
