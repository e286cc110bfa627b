#pragma once
/// @file replier.hpp
/// @brief Replier<Req, Rep>: the REQ-REP server; takes requests and answers them.

#include <chrono>
#include <cstring>
#include <type_traits>

#include "icom/internal/endpoint_base.hpp"

namespace icom {

/// @brief A received request: read it like a Sample, answer it with Replier::reply().
///
/// Thread-safety: not thread-safe; may be moved to another thread.
template <class Req>
class Request : public Sample<Req> {
 public:
  Request() noexcept = default;
  explicit Request(Sample<Req>&& sample) noexcept : Sample<Req>(std::move(sample)) {}
  /// The id that pairs the reply with this request.
  std::uint64_t correlation() const noexcept { return this->handle_.slot().correlation; }
  std::uint64_t origin() const noexcept { return this->handle_.slot().origin; }
};

/// @brief The REQ-REP server: each request of the topic reaches exactly one replier
/// (several repliers share the load); the reply goes back to the requester that sent it.
///
/// Created by Domain::replier<Req, Rep>(); move-only.
/// Thread-safety: not thread-safe (one thread uses it), except close() and statistics(),
/// which any thread may call.
template <class Req, class Rep>
class Replier : public internal::EndpointBase {
  static_assert(Message<Req> && !std::is_same_v<Req, Frame>,
                "requests are structs or generated types, not frames");
  static_assert(Message<Rep> && !std::is_same_v<Rep, Frame>,
                "replies are structs or generated types, not frames");

 public:
  Replier() noexcept = default;

  /// @brief Waits up to `timeout` for the next request.
  Result<Request<Req>> receive(std::chrono::nanoseconds timeout) noexcept {
    return receive_until(internal::deadline_after(timeout));
  }
  Result<Request<Req>> try_receive() noexcept { return receive_until(internal::Clock::time_point::min()); }

  /// @brief Loans a reply slot to fill in place.
  Result<Loan<Rep>> loan_reply() noexcept {
    if (!transport_) return Result<Loan<Rep>>(Errc::closed);
    if constexpr (idl::Variable<Rep>) {
      return internal::TypedWrite<Rep>::loan(transport_, internal::Lane::reply);
    } else {
      auto slot = transport_->loan(internal::Lane::reply, sizeof(Rep));
      if (!slot) return Result<Loan<Rep>>(slot.error());
      return Loan<Rep>(internal::LoanHandle(transport_, *slot));
    }
  }
  /// @brief Sends a loaned reply to the requester of `to`. A requester that is gone (or
  /// gave up) is not an error: the reply is dropped and counted.
  Result<void> reply(const Request<Req>& to, Loan<Rep>&& reply) noexcept {
    if constexpr (idl::Variable<Rep>) {
      return internal::TypedWrite<Rep>::publish(std::move(reply), internal::Lane::reply, &stamp, &to);
    } else {
      auto handle = std::move(reply.handle_);
      if (!handle.valid()) return Result<void>(Errc::closed);
      stamp(handle.slot(), &to);
      return handle.publish();
    }
  }
  /// @brief Copies `value` into a reply to `to` and sends it.
  Result<void> reply(const Request<Req>& to, const Rep& value) noexcept {
    if constexpr (idl::Variable<Rep>) {
      if (!transport_) return Result<void>(Errc::closed);
      return internal::TypedWrite<Rep>::publish_value(*transport_, internal::Lane::reply, value, &stamp, &to);
    } else {
      auto slot = loan_reply();
      if (!slot) return Result<void>(slot.error());
      std::memcpy(static_cast<void*>(slot->get()), &value, sizeof(Rep));
      return reply(to, std::move(*slot));
    }
  }
  /// @brief Waits for one request, answers it with `handler(const Req&) -> Rep`.
  template <class Handler>
    requires std::is_invocable_r_v<Rep, Handler&, const Req&>
  Result<void> serve(Handler&& handler, std::chrono::nanoseconds timeout) {
    auto request = receive(timeout);
    if (!request) return Result<void>(request.error());
    return reply(*request, static_cast<Rep>(handler(**request)));
  }

 private:
  friend class Domain;
  explicit Replier(std::shared_ptr<internal::TopicTransport> transport) noexcept
      : EndpointBase(std::move(transport)) {}
  Result<Request<Req>> receive_until(internal::Clock::time_point deadline) noexcept {
    if (!transport_) return Result<Request<Req>>(Errc::closed);
    for (;;) {
      auto slot = transport_->receive(internal::Lane::primary, 0, deadline);
      if (!slot) return Result<Request<Req>>(slot.error());
      if constexpr (idl::Variable<Req>) {
        // A request whose CDR does not decode is refused (counted, logged); the next is taken.
        if (auto sample = internal::TypedRead<Req>::sample(transport_, *slot))
          return Request<Req>(std::move(sample));
      } else {
        return Request<Req>(Sample<Req>(internal::SampleHandle(transport_, *slot)));
      }
    }
  }
  // Addresses a reply to the requester of the Request at `to`.
  static void stamp(internal::SlotView& slot, const void* to) noexcept {
    const auto& request = *static_cast<const Request<Req>*>(to);
    slot.correlation = request.correlation();
    slot.origin = request.origin();
  }
};

}  // namespace icom
