#pragma once
// ChannelTransport: TopicTransport over a Channel, the zero-copy slot protocol. The inproc
// and shm transports are this, constructed over different memory.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string_view>

#include "channel/channel.hpp"
#include "channel/memory.hpp"
#include "endpoint_counters.hpp"
#include "icom/internal/topic_transport.hpp"

namespace icom::internal {

class __attribute__((visibility("hidden"))) ChannelTransport : public TopicTransport {
 public:
  // Takes over `participant`, already joined to the channel in `memory`.
  ChannelTransport(std::shared_ptr<ChannelMemory> memory, TopicOptions options, std::uint32_t participant,
                   bool cross_process, std::string_view what);
  ~ChannelTransport() override;

  const TopicOptions& options() const noexcept override { return options_; }
  Result<SlotView> loan(Lane lane, std::size_t size) noexcept override;
  Result<void> publish(SlotView& slot) noexcept override;
  void discard(SlotView& slot) noexcept override;
  Result<SlotView> receive(Lane lane, std::uint64_t correlation,
                           Clock::time_point deadline) noexcept override;
  void release(SlotView& slot) noexcept override;
  void refuse(SlotView& slot, std::string_view why) noexcept override;
  void withdraw(std::uint64_t correlation) noexcept override;
  void close() noexcept override;
  bool closed() const noexcept override { return closed_.load(std::memory_order_acquire); }
  EndpointStatistics statistics() const noexcept override;
  std::size_t readers() noexcept override;

 private:
  WaitContext wait_until(Clock::time_point deadline) const noexcept {
    return {deadline, options_.wait, &closed_, std::chrono::nanoseconds{-1}, options_.timestamps};
  }
  // loan/publish: the deadline is computed only if they have to wait (see WaitContext).
  WaitContext wait_for(std::chrono::nanoseconds timeout) const noexcept {
    return {Clock::time_point{}, options_.wait, &closed_, std::max(timeout, std::chrono::nanoseconds::zero()),
            options_.timestamps};
  }
  // Only the endpoint's thread counts (loan, publish, receive), statistics() only reads.
  static void count(std::atomic<std::uint64_t>& counter, std::uint64_t amount = 1) noexcept {
    EndpointCounters::add(counter, amount);
  }
  void count_error(const ErrorInfo& error) noexcept;

  std::shared_ptr<ChannelMemory> memory_;
  TopicOptions options_;
  Channel channel_;
  std::uint32_t participant_;
  std::atomic<bool> closed_{false};
  EndpointCounters counters_;
  std::atomic<std::uint64_t> refused_{0};
};

}  // namespace icom::internal
