#pragma once
// Who a participant is, in a way that survives pid reuse: pid plus the process' start time.

#include <sys/types.h>

#include <cstdint>

namespace icom::internal {

struct ProcessIdentity {
  pid_t pid = 0;
  std::uint64_t start_time = 0;  // clock ticks after boot, from /proc/<pid>/stat

  // This process (read once per process; a forked child reads its own).
  static ProcessIdentity self() noexcept;
  // True while the process runs and is the one recorded (not a zombie, not a reused pid).
  bool alive() const noexcept;
};

}  // namespace icom::internal
