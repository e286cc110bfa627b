#pragma once
// One run of a system per host and user (docs/placement.md, "One run per system"): a lock
// file, flock()ed for as long as the run (its launcher and janitor) lives and released by
// the kernel when they die, holding the pid of every launcher of the system. A run that
// joins on purpose (`--join`, `[system] join = true`) shares it with other joining runs.

#include <sys/types.h>

#include <string>
#include <vector>

namespace compage::runtime {

/// The lock file of system `system` on this host for this user. The one place its path is made.
std::string run_lock_path(const std::string& system);

/// The pids of the live launchers of `system` on this host, as its lock file lists them.
std::vector<pid_t> running_launchers(const std::string& system);

/// Held by a run from before its first process starts until its last one ends.
class RunLock {
 public:
  /// @throws compage::Error naming the pid(s) of the running launcher(s) when `system` runs
  /// already and this run (join) or that one does not join.
  RunLock(const std::string& system, bool join);
  ~RunLock();  ///< removes the file when no other run holds it
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

  int fd() const noexcept { return fd_; }
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

/// Removes the lock file `path` (open as `fd`) if no other run holds it. For a process that
/// ends (the launcher, or its janitor after a kill -9 of the launcher).
void release_run_lock(int fd, const char* path) noexcept;

/// True while `pid` is a process that has not ended (neither gone nor a zombie), by its
/// /proc/PID/stat. Only open/read/close: safe in a child forked from a threaded process.
bool process_alive(pid_t pid) noexcept;

}  // namespace compage::runtime
