#pragma once
/// @file internal/typed_slots.hpp
/// @brief Internal: how the endpoints write and read generated types with strings or
/// sequences (idl::Variable), for every transport; the slot conventions are those of
/// internal/type_ops.hpp.

#include <exception>
#include <memory>
#include <new>
#include <string>
#include <utility>

#include "icom/internal/topic_transport.hpp"
#include "icom/internal/type_ops.hpp"
#include "icom/loan.hpp"
#include "icom/sample.hpp"

namespace icom::internal {

/// Whether the slots of `transport` hold objects (inproc) rather than CDR (shm, DDS).
inline bool holds_objects(const TopicTransport& transport) noexcept {
  return transport.options().transport == Transport::inproc;
}

template <class T>
struct TypedWrite {
  // Stamps a slot just before it is published (REQ-REP replies: correlation and origin).
  using Stamp = void (*)(SlotView&, const void*) noexcept;

  static Result<Loan<T>> loan(const std::shared_ptr<TopicTransport>& transport, Lane lane) noexcept {
    Loan<T> loan;
    if (holds_objects(*transport)) {
      auto slot = transport->loan(lane, sizeof(T));  // the transport destroyed its last object
      if (!slot) return Result<Loan<T>>(slot.error());
      loan.handle_ = LoanHandle(transport, *slot);
      loan.object_ = ::new (static_cast<void*>(slot->data)) T{};
      return loan;
    }
    loan.owned_.reset(new (std::nothrow) T{});
    if (loan.owned_ == nullptr) return Result<Loan<T>>(Errc::too_large, transport->options().name);
    loan.object_ = loan.owned_.get();
    loan.transport_ = transport;
    return loan;
  }

  // Publishes a loan; `stamp` (with `context`) fills the slot's REQ-REP fields; `sent` gets
  // the slot as published.
  static Result<void> publish(Loan<T>&& loan, Lane lane, Stamp stamp = nullptr, const void* context = nullptr,
                              SlotView* sent = nullptr) noexcept {
    if (!loan) return Result<void>(Errc::closed);
    loan.object_ = nullptr;
    if (loan.handle_.valid()) {
      auto handle = std::move(loan.handle_);
      if (!idl::cdr_check_bounds(*std::launder(reinterpret_cast<const T*>(handle.slot().data))))
        return Result<void>(Errc::too_large, transport_name(handle));  // the handle discards the slot
      if (stamp != nullptr) stamp(handle.slot(), context);
      return handle.publish(sent);
    }
    auto transport = std::move(loan.transport_);
    auto owned = std::move(loan.owned_);
    return serialise(*transport, lane, *owned, stamp, context, sent);
  }

  // Copies (inproc: copy-constructs in the slot; elsewhere serialises) and publishes.
  static Result<void> publish_value(TopicTransport& transport, Lane lane, const T& value,
                                    Stamp stamp = nullptr, const void* context = nullptr,
                                    SlotView* sent = nullptr) noexcept {
    if (holds_objects(transport)) return place(transport, lane, value, stamp, context, sent);
    return serialise(transport, lane, value, stamp, context, sent);
  }
  // Moves the value into the slot on inproc (no copy of its strings and vectors).
  static Result<void> publish_value(TopicTransport& transport, Lane lane, T&& value, Stamp stamp = nullptr,
                                    const void* context = nullptr, SlotView* sent = nullptr) noexcept {
    if (holds_objects(transport)) return place(transport, lane, std::move(value), stamp, context, sent);
    return serialise(transport, lane, value, stamp, context, sent);
  }

 private:
  static std::string_view transport_name(const LoanHandle& handle) noexcept { return handle.topic(); }

  template <class V>
  static Result<void> place(TopicTransport& transport, Lane lane, V&& value, Stamp stamp, const void* context,
                            SlotView* sent) noexcept {
    // The bounds hold on every transport, though inproc never serialises.
    if (!idl::cdr_check_bounds(value)) return Result<void>(Errc::too_large, transport.options().name);
    auto slot = transport.loan(lane, sizeof(T));
    if (!slot) return Result<void>(slot.error());
    try {
      ::new (static_cast<void*>(slot->data)) T(std::forward<V>(value));
    } catch (...) {  // std::bad_alloc copying a string or vector
      ::new (static_cast<void*>(slot->data)) T{};
      transport.discard(*slot);
      return Result<void>(Errc::too_large, transport.options().name);
    }
    if (stamp != nullptr) stamp(*slot, context);
    auto result = transport.publish(*slot);
    if (sent != nullptr) *sent = *slot;
    return result;
  }

  static Result<void> serialise(TopicTransport& transport, Lane lane, const T& value, Stamp stamp,
                                const void* context, SlotView* sent) noexcept {
    const std::size_t size = idl::cdr_size(value);
    auto slot = transport.loan(lane, size);
    if (!slot) return Result<void>(slot.error());
    std::size_t written = 0;
    if (!idl::cdr_write(value, {slot->data, slot->capacity}, written)) {  // a member above its bound
      transport.discard(*slot);
      return Result<void>(Errc::too_large, transport.options().name);
    }
    slot->size = written;
    if (stamp != nullptr) stamp(*slot, context);
    auto result = transport.publish(*slot);
    if (sent != nullptr) *sent = *slot;
    return result;
  }
};

template <class T>
struct TypedRead {
  // The sample of a received slot; empty (the slot refused: counted and logged by the
  // transport) when its CDR does not decode.
  static Sample<T> sample(std::shared_ptr<TopicTransport> transport, SlotView& slot) noexcept {
    if (holds_objects(*transport)) return Sample<T>(SampleHandle(std::move(transport), slot), nullptr);
    std::unique_ptr<T> owned(new (std::nothrow) T{});
    idl::CdrStatus status;
    if (owned == nullptr) {
      status.error = idl::CdrError::too_large;
    } else {
      try {
        status = idl::cdr_read(std::span<const std::byte>(slot.data, slot.size), *owned);
      } catch (...) {  // std::bad_alloc: a claimed length the bytes could hold, memory could not
        status = idl::CdrStatus{idl::CdrError::too_large, 0, {}};
      }
    }
    if (!status) {
      std::string why;
      try {
        why = std::string(idl::to_string(status.error)) + " at byte " + std::to_string(status.offset) +
              (status.path.empty() ? "" : " (" + status.path + ")");
      } catch (...) {
      }
      transport->refuse(slot, why);
      return Sample<T>();
    }
    return Sample<T>(SampleHandle(std::move(transport), slot), std::move(owned));
  }
};

}  // namespace icom::internal
