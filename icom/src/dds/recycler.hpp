#pragma once
// Blocks of memory for serialised samples and slots, recycled (see Recycler).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

namespace icom::internal::dds {

// A block of memory (64-byte aligned).
struct Block {
  std::byte* data = nullptr;
  std::size_t capacity = 0;
};

// Blocks for serialised samples and slots, kept when given back so that the next large message
// reuses memory that is mapped and warm. Thread-safe: Cyclone's receive thread, the writers'
// threads and whoever drops the last reference to a sample give blocks back. Blocks below
// kMinKept come from and go to the heap directly (malloc serves those well). Reference-counted
// by hand (retain/drop): the serdatas that hold its blocks are plain C structs.
class Recycler {
 public:
  static constexpr std::size_t kMinKept = 64 * 1024;
  static constexpr std::size_t kMaxKeptBlocks = 16;
  static constexpr std::size_t kMaxKeptBytes = 192u << 20;

  // A new recycler with one reference (the caller's).
  static Recycler* create();
  void retain() noexcept { refs_.fetch_add(1, std::memory_order_relaxed); }
  void drop() noexcept;

  // A block of at least `size` bytes; data == nullptr when memory runs out.
  Block acquire(std::size_t size) noexcept;
  void release(Block block) noexcept;

  // Blocks kept now, for tests.
  std::size_t kept() noexcept;

 private:
  Recycler() = default;
  ~Recycler();
  std::atomic<std::uint32_t> refs_{1};
  std::mutex mutex_;
  std::vector<Block> kept_;  // most recently released last
  std::size_t kept_bytes_ = 0;
};

}  // namespace icom::internal::dds
