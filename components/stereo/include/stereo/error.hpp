#pragma once
/// @file
/// @brief The one exception type of the stereo library.

#include <stdexcept>
#include <string>

namespace stereo {

/// @brief Thrown for bad input or configuration: the message names the file or the parameter
/// at fault and the values involved. Setup and per-frame checks throw it; the kernels never do.
/// @note Immutable after construction; safe to share between threads.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace stereo
