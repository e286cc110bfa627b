#pragma once
// The command line of a process group's process: `compage run-group FILE --group NAME ...`.
// One definition for both ends: the launcher writes it with to_argv(), the child reads it with
// parse(), so the two can never drift apart (docs/placement.md, "How it runs").

#include <sys/types.h>

#include <string>
#include <vector>

namespace compage::runtime {

/// What a child needs to configure itself exactly like the launcher did.
struct ChildCommand {
  std::string executable;                 ///< the program to run (argv[0]; not parsed)
  std::string file;                       ///< the .ini
  std::string group;                      ///< --group: the process group to run
  pid_t parent_pid = 0;                   ///< --parent-pid: the launcher (0: not checked)
  std::string host;                       ///< --host: the part of a multi-host system
  std::vector<std::string> plugin_paths;  ///< -P, in order
  std::vector<std::string> overrides;     ///< --set, in order (the shorthands included)
  int crash_fd = -1;                      ///< --crash-fd: where a fatal signal names the instance

  /// The whole argv: executable, "run-group", then the options parse() reads.
  std::vector<std::string> to_argv() const;

  /// Reads the arguments after "run-group" (executable stays empty).
  /// @throws compage::Error naming the argument that is unknown, lacks a value or is malformed.
  static ChildCommand parse(const std::vector<std::string>& arguments);

  bool operator==(const ChildCommand&) const = default;
};

}  // namespace compage::runtime
