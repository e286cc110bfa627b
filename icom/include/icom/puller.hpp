#pragma once
/// @file puller.hpp
/// @brief Puller<T>: the PUSH-PULL reader; the pullers of a topic share its messages, each taken by exactly one.

#include "icom/internal/endpoint_base.hpp"

namespace icom {

/// @brief The PUSH-PULL reader; the pullers of a topic share its messages, each taken by exactly one.
///
/// Created by Domain::puller<T>(); move-only; empty when default-constructed or moved from.
/// Thread-safety: not thread-safe (one thread uses it), except close() and statistics(),
/// which any thread may call.
template <class T>
class Puller : public internal::ReaderEndpoint<T> {
 public:
  Puller() noexcept = default;

 private:
  friend class Domain;
  explicit Puller(std::shared_ptr<internal::TopicTransport> transport) noexcept
      : internal::ReaderEndpoint<T>(std::move(transport)) {}
};

}  // namespace icom
