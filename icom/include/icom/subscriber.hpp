#pragma once
/// @file subscriber.hpp
/// @brief Subscriber<T>: the PUB-SUB reader; gets every message of the topic, or with keep_latest the newest one.

#include "icom/internal/endpoint_base.hpp"

namespace icom {

/// @brief The PUB-SUB reader; gets every message of the topic, or with keep_latest the newest one.
///
/// Created by Domain::subscriber<T>(); move-only; empty when default-constructed or moved from.
/// Thread-safety: not thread-safe (one thread uses it), except close() and statistics(),
/// which any thread may call.
template <class T>
class Subscriber : public internal::ReaderEndpoint<T> {
 public:
  Subscriber() noexcept = default;

 private:
  friend class Domain;
  explicit Subscriber(std::shared_ptr<internal::TopicTransport> transport) noexcept
      : internal::ReaderEndpoint<T>(std::move(transport)) {}
};

}  // namespace icom
