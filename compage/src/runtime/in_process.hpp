#pragma once
// One process's share of a run: a System of the instances it runs, until a signal, the
// duration, a stop request or every loop done; its control endpoint meanwhile. `compage run`
// of a system without process groups, and each process group's process (`run-group`).

#include <functional>
#include <stop_token>
#include <string>

#include "compage/config.hpp"

namespace compage::runtime {

/// The log pattern of a process of a launcher: every line names the process group (or
/// "launcher") and the logger (instance).
std::string process_log_pattern(const std::string& group);

struct InProcessOptions {
  std::string group;                  ///< the process group this process runs; "" for `compage run`
  std::function<void()> before_exit;  ///< removes what the run owns, for an exit without destructors
  std::stop_token stop;               ///< stops it as a first SIGINT/SIGTERM does
};

/// The result of run_in_process().
struct InProcessResult {
  int exit_code = 0;           ///< 0 a clean stop, 1 an instance failed
  std::string system_stop_by;  ///< the instance that asked the whole system to stop, if any
};

/// Runs `config`'s instances in this process. A loop that does not stop ends the process
/// (std::_Exit(1), after before_exit): its thread still runs.
/// @throws Error when an instance fails to initialise (not when a stop signal interrupted it).
InProcessResult run_in_process(const SystemConfig& config, const InProcessOptions& options);

}  // namespace compage::runtime
