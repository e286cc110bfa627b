#pragma once
// The memory a Channel lives in: a heap block (inproc) or a mapped segment (shm).

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <new>

namespace icom::internal {

class ChannelMemory {
 public:
  virtual ~ChannelMemory() = default;
  ChannelMemory(const ChannelMemory&) = delete;
  ChannelMemory& operator=(const ChannelMemory&) = delete;
  std::byte* base() const noexcept { return base_; }
  std::size_t size() const noexcept { return size_; }
  // Called after the last participant left: a segment removes its name.
  virtual void on_last_leave() noexcept {}
  // For messages: "shm segment <path>" or "in-process".
  virtual const char* kind() const noexcept { return "in-process"; }

 protected:
  ChannelMemory() noexcept = default;
  std::byte* base_ = nullptr;
  std::size_t size_ = 0;
};

// A zeroed, cache-line aligned heap block for an in-process topic.
class HeapMemory final : public ChannelMemory {
 public:
  explicit HeapMemory(std::size_t size) {
    const std::size_t rounded = (size + 63) / 64 * 64;
    base_ = static_cast<std::byte*>(std::aligned_alloc(64, rounded));
    if (!base_) throw std::bad_alloc();
    std::memset(base_, 0, rounded);
    size_ = size;
  }
  ~HeapMemory() override { std::free(base_); }
};

}  // namespace icom::internal
