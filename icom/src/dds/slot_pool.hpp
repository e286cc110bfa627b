#pragma once
// SlotPool: the slots of one DDS endpoint, in blocks of its participant's Recycler.
//
// A slot's memory is a recycler block with room for a wire format's CDR prefix before the
// slot's data and its padding after (kSlotHeadroom, kSlotTailroom), so that publish() can hand
// the block to Cyclone as the serialised sample (take_block; see dds/envelope_serdata.hpp).
// Such a block is Cyclone's from then on; the slot gets another at its next loan. A reader's
// slot may instead be the block a large sample was received into (adopt): the slot's data then
// points at the message inside it.

#include <dds/ddsi/ddsi_serdata.h>

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "dds/recycler.hpp"
#include "icom/internal/topic_transport.hpp"

namespace icom::internal::dds {

// Thread-safe: the endpoint's thread takes slots, its loans and samples give them back from
// any thread.
class SlotPool {
 public:
  // `count` slots (none holds memory yet); `topic` names the endpoint's topic in errors and
  // outlives the pool.
  SlotPool(Recycler& recycler, const std::string& topic, std::size_t count);
  ~SlotPool();  // gives every block back
  SlotPool(const SlotPool&) = delete;
  SlotPool& operator=(const SlotPool&) = delete;

  // A free slot of at least `capacity` bytes, `size` of them in use; Errc::would_block when
  // every slot is held, Errc::too_large when memory runs out.
  Result<SlotView> grab(std::uint32_t lane, std::size_t size, std::size_t capacity) noexcept;
  // A free slot whose memory becomes the block of `source` (the slot's old block goes to the
  // serdata, and to the recycler with it); `message` points into that block, `size` bytes of
  // slot (a frame's header, written just before the payload, included). A slot with
  // data == nullptr when `source` is not ours alone; Errc::would_block when every slot is held.
  Result<SlotView> adopt(std::uint32_t lane, ddsi_serdata* source, std::byte* message,
                         std::size_t size) noexcept;
  // The slot is free again (a slot whose block was taken is free already).
  void give_back(const SlotView& slot) noexcept;
  // The block of our slot `slot`, kSlotHeadroom bytes before its data, for the caller to keep;
  // the slot is free, without memory, and takes another block at its next loan. Empty when
  // `slot` is not one of ours.
  Block take_block(const SlotView& slot) noexcept;

 private:
  struct Buffer {
    Block block;
    std::byte* data = nullptr;  // the slot's first byte
    std::size_t capacity = 0;   // what a loan may use: block.capacity - headroom - tailroom
    bool busy = false;
  };
  Recycler& recycler_;
  const std::string& topic_;
  std::mutex mutex_;
  std::vector<Buffer> buffers_;
};

}  // namespace icom::internal::dds
