#pragma once
// `compage run` of a system with process groups: the launcher starts one child process per
// group (`compage run-group FILE --group NAME`, no shell), runs the main process's instances
// itself, supervises the children (restart policy, backoff, limits) and propagates shutdown.
// See docs/placement.md.

#include <string>
#include <vector>

#include "compage/config.hpp"

namespace compage::runtime {

/// What a child needs to configure itself exactly like the launcher did.
struct ChildCommand {
  std::string executable;               ///< this program (/proc/self/exe)
  std::string file;                     ///< the .ini
  std::vector<std::string> plugin_paths;
  std::vector<std::string> overrides;   ///< every --set, the shorthands included
  std::string host;                     ///< --host: the part of a multi-host system
};

class RunLock;

/// Runs `config` (which has process groups). Returns the exit code of `compage run`.
/// Call from the main thread, with no other thread started yet, after
/// set_control_launcher(getpid()) for a system on one host. `lock` (this run's, or nullptr)
/// is held by the janitor too until it has cleaned up after this process.
int run_launcher(const SystemConfig& config, const ChildCommand& child, const RunLock* lock);

/// Removes the shm segments of `config`'s topics and control endpoints this run owns (see
/// owned_segments): for a process that ends without its destructors.
void remove_owned_segments(const SystemConfig& config);

/// The log pattern of a child: every line names the process group and the logger (instance).
std::string child_log_pattern(const std::string& group);

/// The shared-memory segments (full paths, icom::shm_segment_path) of the topics this system
/// owns on its host: shm there, not external. Used to clean up after children that were killed.
std::vector<std::string> owned_segments(const SystemConfig& config);

}  // namespace compage::runtime
