#pragma once
// Applying an instance's thread settings to the calling thread (private).

#include <spdlog/logger.h>

#include "compage/config.hpp"

namespace compage::detail {

/// Names the thread after the instance and applies affinity, scheduling and mlock. A setting
/// that cannot be applied is logged as a warning, or thrown as compage::Error when `strict`.
void apply_thread_settings(const InstanceConfig& instance, spdlog::logger& log, bool strict);

}  // namespace compage::detail
