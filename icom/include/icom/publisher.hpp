#pragma once
/// @file publisher.hpp
/// @brief Publisher<T>: the PUB-SUB writer; every Subscriber of the topic gets each message (subject to the policy).

#include "icom/internal/endpoint_base.hpp"

namespace icom {

/// @brief The PUB-SUB writer; every Subscriber of the topic gets each message (subject to the policy).
///
/// Created by Domain::publisher<T>(); move-only; empty when default-constructed or moved from.
/// Thread-safety: not thread-safe (one thread uses it), except close() and statistics(),
/// which any thread may call.
template <class T>
class Publisher : public internal::WriterEndpoint<T> {
 public:
  Publisher() noexcept = default;

 private:
  friend class Domain;
  explicit Publisher(std::shared_ptr<internal::TopicTransport> transport) noexcept
      : internal::WriterEndpoint<T>(std::move(transport)) {}
};

}  // namespace icom
