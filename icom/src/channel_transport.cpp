#include "channel_transport.hpp"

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
  if (error == Errc::timeout) count(timeouts_);
  if (error == Errc::would_block) count(would_block_);
}

Result<SlotView> ChannelTransport::loan(Lane lane, std::size_t size) noexcept {
  if (closed()) return Result<SlotView>(Errc::stopped, options_.name);
  auto slot = channel_.loan(participant_, lane, size, wait_for(options_.block_timeout));
  if (!slot) {
    count_error(slot.error());
    return slot;
  }
  count(dropped_, slot->dropped);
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
  count(dropped_, slot.dropped);
  if (slot.dropped == 0 || slot.lane == 0) {
    count(messages_);
    count(bytes_, slot.size);
  }
  return result;
}

void ChannelTransport::discard(SlotView& slot) noexcept { channel_.discard(participant_, slot); }

Result<SlotView> ChannelTransport::receive(Lane lane, std::uint64_t correlation, Clock::time_point deadline) noexcept {
  if (closed()) return Result<SlotView>(Errc::stopped, options_.name);
  auto slot = channel_.take(participant_, lane, correlation, wait_until(deadline));
  if (!slot) {
    count_error(slot.error());
    return slot;
  }
  count(messages_);
  count(bytes_, slot->size);
  count(skipped_, slot->skipped);
  return slot;
}

void ChannelTransport::release(SlotView& slot) noexcept { channel_.release(participant_, slot); }

void ChannelTransport::withdraw(std::uint64_t correlation) noexcept { channel_.withdraw(participant_, correlation); }

void ChannelTransport::close() noexcept {
  closed_.store(true, std::memory_order_release);
  channel_.wake_all();
}

EndpointStatistics ChannelTransport::statistics() const noexcept {
  EndpointStatistics stats;
  stats.messages = messages_.load(std::memory_order_relaxed);
  stats.bytes = bytes_.load(std::memory_order_relaxed);
  stats.skipped = skipped_.load(std::memory_order_relaxed);
  stats.dropped = dropped_.load(std::memory_order_relaxed);
  stats.timeouts = timeouts_.load(std::memory_order_relaxed);
  stats.would_block = would_block_.load(std::memory_order_relaxed);
  return stats;
}

}  // namespace icom::internal
