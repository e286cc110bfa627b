#pragma once
/// @file error.hpp
/// @brief The exception icom throws on configuration and set-up errors.

#include <stdexcept>
#include <string>

namespace icom {

/// @brief Thrown by set-up: a bad topic configuration, a shared-memory segment that cannot be
/// created or attached, two different message types on one topic, a corrupt segment header.
///
/// The message is complete: it names the topic, the segment or the option it is about. The
/// messaging hot path never throws; it returns Result (see result.hpp).
/// Thread-safety: an immutable value; safe to share.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace icom
