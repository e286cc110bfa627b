#pragma once
/// @file error.hpp
/// @brief The one exception type of compage's configuration, loading and start-up layers.

#include <stdexcept>
#include <string>

namespace compage {

/// @brief Thrown by configuration, plugin loading and system start-up.
///
/// The message is complete and ready to print: it names the file and line, the key, the
/// plugin file or the instance the problem is about. Several problems found in one pass
/// (for example by validation) are reported together, one per line.
/// Thread-safety: an immutable value; safe to share.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace compage
