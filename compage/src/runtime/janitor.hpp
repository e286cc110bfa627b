#pragma once
// What a run leaves in icom's segment directory, and the janitor: a process forked before any
// thread exists that removes it when the launcher is killed (docs/placement.md, "Segments after
// a kill -9 of the launcher"). The launcher's children then die of PR_SET_PDEATHSIG, nobody
// leaves the shm topics they shared, and the janitor waits for those children to be gone and
// unlinks the system's segments. The launcher tells it the children's pids over a pipe (+pid
// started, -pid reaped); EOF means the launcher is gone.

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

#include "compage/config.hpp"

namespace compage::runtime {

class RunLock;

/// The shared-memory segments (full paths, icom::shm_segment_path) of the topics this system
/// owns on its host: shm there, not external, and its control endpoints. Used to clean up
/// after children that were killed.
std::vector<std::string> owned_segments(const SystemConfig& config);

/// Unlinks `segments` (full paths); a name that is not there any more is fine.
void unlink_segments(const std::vector<std::string>& segments) noexcept;

/// Removes the shm segments of `config` this run owns (see owned_segments): for a process
/// that ends without its destructors.
void remove_owned_segments(const SystemConfig& config);

/// The janitor process of a launcher. Thread-safety: one thread (the launcher's main thread).
class Janitor {
 public:
  /// Forks it: call before any thread exists. `lock` (or nullptr) is held by the janitor too,
  /// until it has removed `segments`. @throws compage::Error when pipe or fork fails.
  Janitor(std::vector<std::string> segments, const RunLock* lock);
  ~Janitor();  ///< closes the pipe (it cleans up what is left and exits) and reaps it
  Janitor(const Janitor&) = delete;
  Janitor& operator=(const Janitor&) = delete;

  void started(pid_t child) noexcept;
  void reaped(pid_t child) noexcept;
  pid_t pid() const noexcept { return pid_; }

  /// If the janitor died (it is in a process group of its own, so a stray kill reaches it
  /// alone): how it ended (a waitpid status), and it is reaped. Then restart() starts another.
  std::optional<int> ended();
  /// A new janitor, told of the children `live`. Forked from a process with threads: the
  /// child only reads a pipe, sleeps and unlinks (malloc is fork-safe in glibc).
  /// @throws compage::Error as the constructor.
  void restart(const std::vector<pid_t>& live);

 private:
  void start();
  void send(std::int32_t message) noexcept;

  std::vector<std::string> segments_;
  int lock_fd_ = -1;
  std::string lock_path_;
  pid_t pid_ = -1;
  int fd_ = -1;
};

}  // namespace compage::runtime
