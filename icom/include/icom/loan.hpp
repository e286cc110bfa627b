#pragma once
/// @file loan.hpp
/// @brief Loan<T>: a slot lent to a writer, filled in place, then published.

#include <cstddef>
#include <memory>
#include <new>
#include <span>
#include <utility>

#include "icom/frame.hpp"
#include "icom/idl/traits.hpp"
#include "icom/internal/topic_transport.hpp"

namespace icom {

template <class Req, class Rep>
class Requester;
template <class Req, class Rep>
class Replier;

namespace internal {
template <class T>
class WriterEndpoint;
template <class T>
struct TypedWrite;
/// Owns a loaned slot; gives it back unless it was published. Move-only.
class LoanHandle {
 public:
  LoanHandle() noexcept = default;
  LoanHandle(std::shared_ptr<TopicTransport> transport, const SlotView& slot) noexcept
      : transport_(std::move(transport)), slot_(slot) {}
  LoanHandle(LoanHandle&& other) noexcept
      : transport_(std::move(other.transport_)), slot_(std::exchange(other.slot_, SlotView{})) {}
  LoanHandle& operator=(LoanHandle&& other) noexcept {
    if (this != &other) {
      reset();
      transport_ = std::move(other.transport_);
      slot_ = std::exchange(other.slot_, SlotView{});
    }
    return *this;
  }
  ~LoanHandle() { reset(); }

  void reset() noexcept {
    if (transport_) {
      transport_->discard(slot_);
      transport_.reset();
    }
    slot_ = SlotView{};
  }
  /// Publishes and empties the handle; `stamped` receives the slot as published (REQ-REP
  /// reads the correlation id from it).
  Result<void> publish(SlotView* stamped = nullptr) noexcept {
    if (!transport_) return Result<void>(Errc::closed);
    auto transport = std::move(transport_);
    auto result = transport->publish(slot_);
    if (stamped) *stamped = slot_;
    slot_ = SlotView{};
    return result;
  }
  bool valid() const noexcept { return transport_ != nullptr; }
  std::string_view topic() const noexcept {
    return transport_ ? std::string_view(transport_->options().name) : "";
  }
  SlotView& slot() noexcept { return slot_; }
  const SlotView& slot() const noexcept { return slot_; }

 private:
  std::shared_ptr<TopicTransport> transport_;
  SlotView slot_;
};
}  // namespace internal

/// @brief A writable message of type T in a transport slot; publish it with the endpoint's
/// publish(std::move(loan)), or drop it to give the slot back.
///
/// The value is default-initialised in place (for trivial types: not cleared).
/// Thread-safety: not thread-safe; may be moved to and dropped in another thread.
template <class T>
class Loan {
 public:
  Loan() noexcept = default;
  T* get() const noexcept { return std::launder(reinterpret_cast<T*>(handle_.slot().data)); }
  T& operator*() const noexcept { return *get(); }
  T* operator->() const noexcept { return get(); }
  explicit operator bool() const noexcept { return handle_.valid(); }

 private:
  template <class> friend class internal::WriterEndpoint;
  template <class, class> friend class Requester;
  template <class, class> friend class Replier;
  explicit Loan(internal::LoanHandle handle) noexcept : handle_(std::move(handle)) {
    ::new (static_cast<void*>(handle_.slot().data)) T;
  }
  internal::LoanHandle handle_;
};

/// @brief A writable frame: header() and payload() refer to the slot itself (no copy).
///
/// Thread-safety: not thread-safe; may be moved to and dropped in another thread.
template <>
class Loan<Frame> {
 public:
  Loan() noexcept = default;
  FrameHeader& header() const noexcept {
    return *std::launder(reinterpret_cast<FrameHeader*>(handle_.slot().data));
  }
  /// The payload: header().payload_size bytes, at most capacity().
  std::span<std::byte> payload() const noexcept {
    const auto size = header().payload_size < capacity() ? static_cast<std::size_t>(header().payload_size) : capacity();
    return {handle_.slot().data + sizeof(FrameHeader), size};
  }
  /// The largest payload the slot holds: the topic's max_payload.
  std::size_t capacity() const noexcept { return handle_.slot().capacity - sizeof(FrameHeader); }
  /// Sets the payload size (up to capacity()); false if too large.
  bool resize(std::size_t payload_bytes) noexcept {
    if (payload_bytes > capacity()) return false;
    header().payload_size = payload_bytes;
    handle_.slot().size = sizeof(FrameHeader) + payload_bytes;
    return true;
  }
  explicit operator bool() const noexcept { return handle_.valid(); }

 private:
  template <class> friend class internal::WriterEndpoint;
  explicit Loan(internal::LoanHandle handle) noexcept : handle_(std::move(handle)) {
    auto* header = ::new (static_cast<void*>(handle_.slot().data)) FrameHeader{};
    header->payload_size = handle_.slot().size - sizeof(FrameHeader);
  }
  internal::LoanHandle handle_;
};

using FrameLoan = Loan<Frame>;

/// @brief A writable message of a generated type with strings or sequences (docs/messages.md):
/// on inproc the object in the slot itself, handed to the readers as it is; on shm and DDS an
/// object of the loan's own, serialised straight into a slot of its exact size when published.
///
/// The value starts as T{} (every member zero or empty, or its IDL @default).
/// Thread-safety: not thread-safe; may be moved to and dropped in another thread.
template <class T>
requires idl::Variable<T>
class Loan<T> {
 public:
  Loan() noexcept = default;
  Loan(Loan&& other) noexcept
      : handle_(std::move(other.handle_)),
        transport_(std::move(other.transport_)),
        owned_(std::move(other.owned_)),
        object_(std::exchange(other.object_, nullptr)) {}
  Loan& operator=(Loan&& other) noexcept {
    if (this != &other) {
      handle_ = std::move(other.handle_);
      transport_ = std::move(other.transport_);
      owned_ = std::move(other.owned_);
      object_ = std::exchange(other.object_, nullptr);
    }
    return *this;
  }
  T* get() const noexcept { return object_; }
  T& operator*() const noexcept { return *object_; }
  T* operator->() const noexcept { return object_; }
  explicit operator bool() const noexcept { return object_ != nullptr; }

 private:
  template <class>
  friend struct internal::TypedWrite;
  internal::LoanHandle handle_;                          // inproc: the slot the object is in
  std::shared_ptr<internal::TopicTransport> transport_;  // shm, DDS: where it is published
  std::unique_ptr<T> owned_;                             // shm, DDS: the object
  T* object_ = nullptr;
};

}  // namespace icom
