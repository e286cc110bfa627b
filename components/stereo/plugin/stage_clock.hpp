#pragma once
/// @file stage_clock.hpp
/// @brief Lap timer for the per-stage times of the stereo stage.

#include <chrono>

namespace stereo::pipeline {

/// @brief Milliseconds since the last lap(). A plain value; one thread uses it.
class StageClock {
 public:
  using Clock = std::chrono::steady_clock;
  /// @brief Milliseconds since construction or the previous lap.
  float lap() {
    const auto now = Clock::now();
    const float ms = std::chrono::duration<float, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }
  /// @brief Milliseconds since construction.
  float total() const { return std::chrono::duration<float, std::milli>(Clock::now() - start_).count(); }

 private:
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = start_;
};

}  // namespace stereo::pipeline
