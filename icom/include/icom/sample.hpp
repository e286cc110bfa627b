#pragma once
/// @file sample.hpp
/// @brief Sample<T>: a received, read-only message that holds its slot until destroyed.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <span>
#include <utility>

#include "icom/frame.hpp"
#include "icom/idl/traits.hpp"
#include "icom/internal/topic_transport.hpp"

namespace icom {

namespace internal {
/// Owns a received slot; releases it when destroyed. Move-only.
class SampleHandle {
 public:
  SampleHandle() noexcept = default;
  SampleHandle(std::shared_ptr<TopicTransport> transport, const SlotView& slot) noexcept
      : transport_(std::move(transport)), slot_(slot) {}
  SampleHandle(SampleHandle&& other) noexcept
      : transport_(std::move(other.transport_)), slot_(std::exchange(other.slot_, SlotView{})) {}
  SampleHandle& operator=(SampleHandle&& other) noexcept {
    if (this != &other) {
      reset();
      transport_ = std::move(other.transport_);
      slot_ = std::exchange(other.slot_, SlotView{});
    }
    return *this;
  }
  ~SampleHandle() { reset(); }
  void reset() noexcept {
    if (transport_) {
      transport_->release(slot_);
      transport_.reset();
    }
    slot_ = SlotView{};
  }
  bool valid() const noexcept { return transport_ != nullptr; }
  const SlotView& slot() const noexcept { return slot_; }

 private:
  std::shared_ptr<TopicTransport> transport_;
  SlotView slot_;
};

/// What every sample tells besides its value.
class SampleBase {
 public:
  /// Publish order on the topic, from 1; lets a stage after PUSH-PULL restore the order.
  std::uint64_t sequence() const noexcept { return handle_.slot().sequence; }
  /// CLOCK_MONOTONIC nanoseconds when it was published; 0 from a writer whose topic options
  /// say `timestamps = false`.
  std::int64_t publish_time_ns() const noexcept { return handle_.slot().publish_time_ns; }
  /// Messages this subscriber skipped just before this one (keep_latest).
  std::uint64_t skipped() const noexcept { return handle_.slot().skipped; }
  /// Gives the slot back now instead of at destruction.
  void release() noexcept { handle_.reset(); }
  explicit operator bool() const noexcept { return handle_.valid(); }

 protected:
  SampleBase() noexcept = default;
  explicit SampleBase(SampleHandle handle) noexcept : handle_(std::move(handle)) {}
  const std::byte* data() const noexcept { return handle_.slot().data; }
  SampleHandle handle_;
};
}  // namespace internal

/// @brief A received message of type T, read in place in the transport's slot.
///
/// Thread-safety: not thread-safe; may be moved to and dropped in another thread.
template <class T>
class Sample : public internal::SampleBase {
 public:
  Sample() noexcept = default;
  explicit Sample(internal::SampleHandle handle) noexcept : SampleBase(std::move(handle)) {}
  const T* get() const noexcept { return std::launder(reinterpret_cast<const T*>(data())); }
  const T& operator*() const noexcept { return *get(); }
  const T* operator->() const noexcept { return get(); }
};

/// @brief A received frame: header() and payload() refer to the slot itself (no copy).
///
/// Thread-safety: not thread-safe; may be moved to and dropped in another thread.
template <>
class Sample<Frame> : public internal::SampleBase {
 public:
  Sample() noexcept = default;
  explicit Sample(internal::SampleHandle handle) noexcept : SampleBase(std::move(handle)) {}
  const FrameHeader& header() const noexcept {
    return *std::launder(reinterpret_cast<const FrameHeader*>(data()));
  }
  /// The payload; its size is checked against the slot by the transport.
  std::span<const std::byte> payload() const noexcept {
    return {data() + sizeof(FrameHeader), handle_.slot().size - sizeof(FrameHeader)};
  }
};

using FrameSample = Sample<Frame>;

namespace internal {
template <class T>
struct TypedRead;
}

/// @brief A received message of a generated type with strings or sequences: on inproc the
/// writer's object itself, in its slot (read-only); on shm and DDS the object decoded from the
/// slot's CDR, which the sample keeps (serialized()) until it is destroyed.
///
/// Thread-safety: not thread-safe; may be moved to and dropped in another thread.
template <class T>
requires idl::Variable<T>
class Sample<T> : public internal::SampleBase {
 public:
  Sample() noexcept = default;
  const T* get() const noexcept { return object_; }
  const T& operator*() const noexcept { return *object_; }
  const T* operator->() const noexcept { return object_; }
  /// shm and DDS: the message's CDR body (idl/cdr.hpp), in the slot; empty on inproc.
  std::span<const std::byte> serialized() const noexcept {
    if (owned_ == nullptr) return {};
    return {data(), handle_.slot().size};
  }

 private:
  template <class>
  friend struct internal::TypedRead;
  Sample(internal::SampleHandle handle, std::unique_ptr<T> owned) noexcept
      : SampleBase(std::move(handle)), owned_(std::move(owned)) {
    object_ = owned_ != nullptr ? owned_.get() : std::launder(reinterpret_cast<const T*>(data()));
  }
  std::unique_ptr<T> owned_;
  const T* object_ = nullptr;
};

}  // namespace icom
