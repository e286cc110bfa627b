#include "dds/slot_pool.hpp"

#include "dds/envelope_serdata.hpp"

namespace icom::internal::dds {

SlotPool::SlotPool(Recycler& recycler, const std::string& topic, std::size_t count)
    : recycler_(recycler), topic_(topic), buffers_(count) {}

SlotPool::~SlotPool() {
  for (auto& buffer : buffers_) recycler_.release(buffer.block);
}

Result<SlotView> SlotPool::grab(std::uint32_t lane, std::size_t size, std::size_t capacity) noexcept {
  std::lock_guard lock(mutex_);
  Buffer* chosen = nullptr;
  for (auto& buffer : buffers_) {
    if (buffer.busy) continue;
    if (buffer.capacity >= capacity) {
      chosen = &buffer;
      break;
    }
    if (chosen == nullptr) chosen = &buffer;
  }
  if (chosen == nullptr) return Result<SlotView>(Errc::would_block, topic_);
  if (chosen->block.data == nullptr || chosen->capacity < capacity) {
    const Block block = recycler_.acquire(kSlotHeadroom + capacity + kSlotTailroom);
    if (block.data == nullptr) return Result<SlotView>(Errc::too_large, topic_);
    recycler_.release(chosen->block);
    chosen->block = block;
  }
  // (Again after an adopted block, whose data pointed into the block elsewhere.)
  chosen->data = chosen->block.data + kSlotHeadroom;
  chosen->capacity = chosen->block.capacity - kSlotHeadroom - kSlotTailroom;
  chosen->busy = true;
  SlotView slot;
  slot.data = chosen->data;
  slot.capacity = chosen->capacity;
  slot.size = size;
  slot.lane = lane;
  slot.index = static_cast<std::uint32_t>(chosen - buffers_.data());
  return slot;
}

Result<SlotView> SlotPool::adopt(std::uint32_t lane, ddsi_serdata* source, std::byte* message,
                                 std::size_t size) noexcept {
  std::lock_guard lock(mutex_);
  Buffer* chosen = nullptr;
  for (auto& buffer : buffers_) {
    if (!buffer.busy) {
      chosen = &buffer;
      break;
    }
  }
  if (chosen == nullptr) return Result<SlotView>(Errc::would_block, topic_);
  Block taken;
  // Ours (the only icom reader of the topic here) and referenced by us and at most the
  // delivery in progress (in a handler: the very call we are in), else copied.
  if (!exchange_block(source, chosen->block, taken, 2)) return SlotView{};
  chosen->block = taken;
  chosen->data = message;
  chosen->capacity =
      taken.capacity >= kSlotHeadroom + kSlotTailroom ? taken.capacity - kSlotHeadroom - kSlotTailroom : 0;
  chosen->busy = true;
  SlotView slot;
  slot.data = message;
  slot.capacity = size;
  slot.size = size;
  slot.lane = lane;
  slot.index = static_cast<std::uint32_t>(chosen - buffers_.data());
  return slot;
}

void SlotPool::give_back(const SlotView& slot) noexcept {
  if (slot.data == nullptr) return;
  std::lock_guard lock(mutex_);
  // A slot whose block went to Cyclone (take_block) has no block of that address any more.
  if (slot.index < buffers_.size() && buffers_[slot.index].data == slot.data)
    buffers_[slot.index].busy = false;
}

Block SlotPool::take_block(const SlotView& slot) noexcept {
  std::lock_guard lock(mutex_);
  if (slot.index >= buffers_.size() || buffers_[slot.index].data != slot.data) return {};
  const Block block = buffers_[slot.index].block;
  buffers_[slot.index] = Buffer{};  // free, without memory: it takes another block at its next loan
  return block;
}

}  // namespace icom::internal::dds
