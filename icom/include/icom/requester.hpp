#pragma once
/// @file requester.hpp
/// @brief Requester<Req, Rep>: the REQ-REP client; sends a request, waits for its reply.

#include <chrono>
#include <cstring>

#include "icom/internal/endpoint_base.hpp"

namespace icom {

/// @brief The REQ-REP client: request() sends a Req to one Replier of the topic and waits
/// for the Rep that carries the same correlation id; a timeout returns Errc::timeout (and
/// withdraws the request if no replier has taken it yet). Several requesters may share a
/// topic; each gets only its own replies.
///
/// Created by Domain::requester<Req, Rep>(); move-only.
/// Thread-safety: not thread-safe (one request at a time, from one thread), except close()
/// and statistics(), which any thread may call.
template <class Req, class Rep>
class Requester : public internal::EndpointBase {
  static_assert(Message<Req> && !std::is_same_v<Req, Frame>,
                "requests are structs or generated types, not frames");
  static_assert(Message<Rep> && !std::is_same_v<Rep, Frame>,
                "replies are structs or generated types, not frames");

 public:
  Requester() noexcept = default;

  /// @brief Loans a request slot to fill in place.
  Result<Loan<Req>> loan() noexcept {
    if (!transport_) return Result<Loan<Req>>(Errc::closed);
    if constexpr (idl::Variable<Req>) {
      return internal::TypedWrite<Req>::loan(transport_, internal::Lane::primary);
    } else {
      auto slot = transport_->loan(internal::Lane::primary, sizeof(Req));
      if (!slot) return Result<Loan<Req>>(slot.error());
      return Loan<Req>(internal::LoanHandle(transport_, *slot));
    }
  }

  /// @brief Sends a loaned request and waits up to `timeout` for its reply.
  Result<Sample<Rep>> request(Loan<Req>&& request, std::chrono::nanoseconds timeout) noexcept {
    const auto deadline = internal::deadline_after(timeout);
    internal::SlotView sent;
    if constexpr (idl::Variable<Req>) {
      auto published = internal::TypedWrite<Req>::publish(std::move(request), internal::Lane::primary,
                                                          nullptr, nullptr, &sent);
      if (!published) return Result<Sample<Rep>>(published.error());
    } else {
      auto handle = std::move(request.handle_);
      if (auto published = handle.publish(&sent); !published) return Result<Sample<Rep>>(published.error());
    }
    return await_reply(sent.correlation, deadline);
  }

  /// @brief Copies `value` into a request (a generated type with strings or sequences:
  /// serialises it, or on inproc copies the object), sends it and waits up to `timeout` for
  /// the reply.
  Result<Sample<Rep>> request(const Req& value, std::chrono::nanoseconds timeout) noexcept {
    if constexpr (idl::Variable<Req>) {
      if (!transport_) return Result<Sample<Rep>>(Errc::closed);
      const auto deadline = internal::deadline_after(timeout);
      internal::SlotView sent;
      auto published = internal::TypedWrite<Req>::publish_value(*transport_, internal::Lane::primary, value,
                                                                nullptr, nullptr, &sent);
      if (!published) return Result<Sample<Rep>>(published.error());
      return await_reply(sent.correlation, deadline);
    } else {
      auto slot = loan();
      if (!slot) return Result<Sample<Rep>>(slot.error());
      std::memcpy(static_cast<void*>(slot->get()), &value, sizeof(Req));
      return request(std::move(*slot), timeout);
    }
  }

 private:
  Result<Sample<Rep>> await_reply(std::uint64_t correlation, internal::Clock::time_point deadline) noexcept {
    auto reply = transport_->receive(internal::Lane::reply, correlation, deadline);
    if (!reply) {
      transport_->withdraw(correlation);
      return Result<Sample<Rep>>(reply.error());
    }
    if constexpr (idl::Variable<Rep>) {
      auto sample = internal::TypedRead<Rep>::sample(transport_, *reply);
      if (!sample) return Result<Sample<Rep>>(Errc::type_mismatch, topic());  // refused, counted, logged
      return sample;
    } else {
      return Sample<Rep>(internal::SampleHandle(transport_, *reply));
    }
  }
  friend class Domain;
  explicit Requester(std::shared_ptr<internal::TopicTransport> transport) noexcept
      : EndpointBase(std::move(transport)) {}
};

}  // namespace icom
