#include "channel/transport.hpp"

#include <cstdio>

#include "icom/frame.hpp"

namespace icom::internal {

ChannelTransport::ChannelTransport(std::shared_ptr<ChannelMemory> memory, TopicOptions options,
                                   std::uint32_t participant, bool cross_process, std::string_view what)
    : memory_(std::move(memory)),
      options_(std::move(options)),
      channel_(memory_->base(), memory_->size(), options_.name, what, cross_process),
      participant_(participant) {}

ChannelTransport::~ChannelTransport() {
  if (channel_.leave(participant_)) memory_->on_last_leave();
}

void ChannelTransport::count_error(const ErrorInfo& error) noexcept {
  if (error == Errc::timeout) count(counters_.timeouts);
  if (error == Errc::would_block) count(counters_.would_block);
}

Result<SlotView> ChannelTransport::loan(Lane lane, std::size_t size) noexcept {
  if (closed()) return Result<SlotView>(Errc::stopped, options_.name);
  auto slot = channel_.loan(participant_, lane, size, wait_for(options_.block_timeout));
  if (!slot) {
    count_error(slot.error());
    return slot;
  }
  count(counters_.dropped, slot->dropped);
  return slot;
}

Result<void> ChannelTransport::publish(SlotView& slot) noexcept {
  if (channel_.geometry().frame && slot.lane == 0 && slot.data) {
    // The header's payload_size is the application's word for the frame's size.
    const auto& header = *reinterpret_cast<const FrameHeader*>(slot.data);
    if (header.payload_size > slot.capacity - sizeof(FrameHeader)) {
      discard(slot);
      return Result<void>(Errc::too_large, options_.name);
    }
    slot.size = sizeof(FrameHeader) + static_cast<std::size_t>(header.payload_size);
  }
  slot.dropped = 0;
  auto result = channel_.publish(participant_, slot, wait_for(options_.block_timeout));
  if (!result) {
    count_error(result.error());
    discard(slot);
    return result;
  }
  count(counters_.dropped, slot.dropped);
  if (slot.dropped == 0 || slot.lane == 0) {
    count(counters_.messages);
    count(counters_.bytes, slot.size);
  }
  return result;
}

void ChannelTransport::discard(SlotView& slot) noexcept {
  channel_.discard(participant_, slot);
}

Result<SlotView> ChannelTransport::receive(Lane lane, std::uint64_t correlation,
                                           Clock::time_point deadline) noexcept {
  if (closed()) return Result<SlotView>(Errc::stopped, options_.name);
  auto slot = channel_.take(participant_, lane, correlation, wait_until(deadline));
  if (!slot) {
    count_error(slot.error());
    return slot;
  }
  // receive_time_ns was read inside the take (see Channel::take_lock_free); recording is a
  // load and a store. 0 on either side: not timed (TopicOptions::timestamps, busy-poll sampling).
  if (slot->receive_time_ns != 0 && slot->publish_time_ns != 0)
    counters_.latency.record(slot->receive_time_ns - slot->publish_time_ns);
  count(counters_.messages);
  count(counters_.bytes, slot->size);
  count(counters_.skipped, slot->skipped);
  return slot;
}

void ChannelTransport::release(SlotView& slot) noexcept {
  channel_.release(participant_, slot);
}

void ChannelTransport::refuse(SlotView& slot, std::string_view why) noexcept {
  // Counted as the reader's, the message's slot given back; logged like DDS's rejected
  // samples (the first 20, then every 1000th per endpoint).
  count(counters_.dropped);
  const std::uint64_t refused = refused_.fetch_add(1, std::memory_order_relaxed);
  if (refused < 20 || refused % 1000 == 0) {
    std::fprintf(stderr, "icom: topic '%s' (%s): refused a message of %zu bytes in slot %u: %.*s\n",
                 options_.name.c_str(), memory_->kind(), slot.size, slot.index, static_cast<int>(why.size()),
                 why.data());
  }
  release(slot);
}

void ChannelTransport::withdraw(std::uint64_t correlation) noexcept {
  channel_.withdraw(participant_, correlation);
}

void ChannelTransport::close() noexcept {
  closed_.store(true, std::memory_order_release);
  channel_.wake_all();
}

EndpointStatistics ChannelTransport::statistics() const noexcept {
  return counters_.snapshot();
}

std::size_t ChannelTransport::readers() noexcept {
  const auto pattern = options_.pattern;
  if (pattern == Pattern::pub_sub) return channel_.count_role(Role::subscriber);
  if (pattern == Pattern::push_pull) return channel_.count_role(Role::puller);
  return 0;
}

}  // namespace icom::internal
