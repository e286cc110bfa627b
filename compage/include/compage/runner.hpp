#pragma once
/// @file runner.hpp
/// @brief Running a whole system as `compage run` does: the in-process instances, the process
/// groups and their supervision, the run lock, the janitor, the control endpoints. The
/// `compage` tool is a command line over these functions; a program that embeds compage calls
/// them the same way (docs/getting-started.md, "Embedding compage").

#include <filesystem>
#include <stop_token>
#include <string>
#include <vector>

#include "compage/config.hpp"

namespace compage {

/// @brief How a system is loaded and run: what `compage run`'s command line says.
///
/// Thread-safety: a plain value.
struct RunOptions {
  /// The system's .ini file. Process groups load it again in their own process.
  std::filesystem::path file;
  /// `instance.key=value` / `system.key=value` overrides (`--set`), applied in order.
  std::vector<std::string> overrides;
  /// Directories searched for plugins before the default search path (`-P`).
  std::vector<std::filesystem::path> plugin_paths;
  /// The part of a multi-host system to run (`--host`); empty in a system without hosts.
  std::string host;
  /// Meet a run of the same system already on this host (`--join`, or `[system] join`).
  bool join = false;
  /// The program whose `run-group` subcommand runs a process group (see run_process_group());
  /// empty: this program (/proc/self/exe).
  std::filesystem::path executable;
  /// Stops the run as a first SIGINT/SIGTERM would, when stop is requested from any thread.
  std::stop_token stop;
};

/// @brief Loads `options.file` as every process of a run does: indexes the plugins of
/// options.plugin_paths then the default search path (a plugin is opened when first used),
/// applies options.overrides and resolves the system for options.host. Blocks SIGINT and
/// SIGTERM in the calling thread first (run() waits for them), so that threads a plugin's
/// libraries start while they are opened inherit the mask; call it from the thread that calls
/// run(), before the program starts threads of its own.
/// @throws Error naming the file, line and key of every problem.
SystemConfig load_system(const RunOptions& options);

/// @brief Runs `config` (from load_system(options)) until a signal, its duration, a stop
/// request (options.stop or a component's), or until every instance is done. The instances
/// without a process group run in this process; each process group runs in a child process
/// (options.executable run-group ...), supervised and restarted by its policy
/// (docs/placement.md). A second run of the system on this host is refused unless both join.
///
/// SIGINT and SIGTERM are blocked in the calling thread and waited for in a thread of run()'s
/// own: call it from the main thread, before other threads start (they would not have them
/// blocked). With process groups it forks, and a child dies with the thread that forked it,
/// so that thread must live until run() returns.
/// @return the exit status of `compage run`: 0 a clean stop, 1 a failure at run time (an
/// instance failed or did not stop, a process group failed).
/// @throws Error when the system cannot run: several hosts without options.host, no instance,
/// a run of it already on this host, or an instance that failed to initialise.
int run(const SystemConfig& config, const RunOptions& options);

/// @brief The process of one process group: what `compage run-group ARGUMENTS` runs, started
/// by run()'s launcher with the arguments it wrote. A program that embeds compage and leaves
/// RunOptions::executable empty must call this when its first argument is `run-group`, with
/// the arguments after it.
/// @return the process's exit status, as run()'s.
/// @throws Error for arguments or a configuration that are not the launcher's, or an instance
/// that failed to initialise.
int run_process_group(const std::vector<std::string>& arguments);

}  // namespace compage
