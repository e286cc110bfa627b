#include "dds/recycler.hpp"

#include <algorithm>
#include <cstdlib>

namespace icom::internal::dds {

namespace {

std::size_t round_up(std::size_t value, std::size_t multiple) noexcept {
  return (value + multiple - 1) / multiple * multiple;
}

Block allocate(std::size_t capacity) noexcept {
  void* memory = std::aligned_alloc(64, capacity);
  if (memory == nullptr) return {};
  return {static_cast<std::byte*>(memory), capacity};
}

}  // namespace

Recycler* Recycler::create() {
  return new Recycler();
}

Recycler::~Recycler() {
  for (const auto& block : kept_) std::free(block.data);
}

void Recycler::drop() noexcept {
  if (refs_.fetch_sub(1, std::memory_order_acq_rel) == 1) delete this;
}

Block Recycler::acquire(std::size_t size) noexcept {
  if (size < kMinKept) return allocate(round_up(std::max<std::size_t>(size, 1), 64));
  {
    std::lock_guard lock(mutex_);
    // The smallest kept block that fits, unless it is more than four times too big (a 9 MiB
    // block is not spent on a 64 KiB message while a fresh one is cheap to make).
    auto best = kept_.end();
    for (auto it = kept_.begin(); it != kept_.end(); ++it) {
      if (it->capacity >= size && it->capacity / 4 <= size &&
          (best == kept_.end() || it->capacity < best->capacity))
        best = it;
    }
    if (best != kept_.end()) {
      const Block block = *best;
      kept_.erase(best);
      kept_bytes_ -= block.capacity;
      return block;
    }
  }
  return allocate(round_up(size, kMinKept));
}

void Recycler::release(Block block) noexcept {
  if (block.data == nullptr) return;
  if (block.capacity < kMinKept) {
    std::free(block.data);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    try {
      kept_.push_back(block);
      kept_bytes_ += block.capacity;
    } catch (...) {
      std::free(block.data);
      return;
    }
    while (kept_.size() > kMaxKeptBlocks || kept_bytes_ > kMaxKeptBytes) {  // the oldest go
      kept_bytes_ -= kept_.front().capacity;
      std::free(kept_.front().data);
      kept_.erase(kept_.begin());
    }
  }
}

std::size_t Recycler::kept() noexcept {
  std::lock_guard lock(mutex_);
  return kept_.size();
}

}  // namespace icom::internal::dds
