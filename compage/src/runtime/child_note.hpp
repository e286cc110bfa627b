#pragma once
// The child -> launcher pipe (`run-group --crash-fd N`): one line a process group's process
// leaves for its launcher before it ends (docs/placement.md, "Crash reports"):
//   "<phase> <instance>\n"     its fatal-signal handler: the instance the signal hit, and
//                              whether it was in its constructor, loop or destructor;
//   "stop-system <instance>\n" an instance asked the whole system to stop.

#include <string>
#include <vector>

namespace compage::runtime {

/// What the launcher read from a child's pipe after the child ended.
struct ChildNote {
  enum class Kind { none, crash, stop_system };
  Kind kind = Kind::none;
  std::string phase;     ///< crash: "constructor", "loop" or "destructor"
  std::string instance;  ///< one of `instances`
};

/// Reads the note in `fd` (non-blocking; -1: none). Anything malformed, or naming an instance
/// not in `instances`, is Kind::none.
ChildNote read_child_note(int fd, const std::vector<std::string>& instances);

/// In the child: from now on a fatal signal (SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT) writes
/// the crash note into `fd` before the process dies of it. Ignored when `fd` is not open.
void install_crash_handlers(int fd);

/// In the child, before it exits: `instance` asked the whole system to stop. Nothing when
/// install_crash_handlers() got no pipe.
void note_system_stop(const std::string& instance);

}  // namespace compage::runtime
