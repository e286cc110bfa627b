#pragma once
/// @file pusher.hpp
/// @brief Pusher<T>: the PUSH-PULL writer; each message reaches exactly one Puller.

#include "icom/internal/endpoint_base.hpp"

namespace icom {

/// @brief The PUSH-PULL writer; each message reaches exactly one Puller.
///
/// Created by Domain::pusher<T>(); move-only; empty when default-constructed or moved from.
/// Thread-safety: not thread-safe (one thread uses it), except close() and statistics(),
/// which any thread may call.
template <class T>
class Pusher : public internal::WriterEndpoint<T> {
 public:
  Pusher() noexcept = default;

 private:
  friend class Domain;
  explicit Pusher(std::shared_ptr<internal::TopicTransport> transport) noexcept
      : internal::WriterEndpoint<T>(std::move(transport)) {}
};

}  // namespace icom
