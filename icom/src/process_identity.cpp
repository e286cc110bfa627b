#include "process_identity.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace icom::internal {
namespace {

struct StatLine {
  bool found = false;
  char state = '?';
  std::uint64_t start_time = 0;
};

// /proc/<pid>/stat: "pid (comm) state ppid ... starttime(22) ..."; comm may hold spaces and
// parentheses, so fields are counted from the last ')'.
StatLine read_stat(pid_t pid) noexcept {
  char path[64];
  std::snprintf(path, sizeof path, "/proc/%d/stat", static_cast<int>(pid));
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return {};
  char buffer[1024];
  const ssize_t length = ::read(fd, buffer, sizeof buffer - 1);
  ::close(fd);
  if (length <= 0) return {};
  buffer[length] = '\0';
  const char* cursor = std::strrchr(buffer, ')');
  if (!cursor || cursor[1] != ' ') return {};
  StatLine line;
  line.found = true;
  line.state = cursor[2];
  // After ')' comes field 3 (state); starttime is field 22.
  int field = 2;
  for (const char* p = cursor + 1; *p; ++p) {
    if (*p == ' ') {
      ++field;
      if (field == 22) {
        line.start_time = std::strtoull(p + 1, nullptr, 10);
        break;
      }
    }
  }
  return line;
}

}  // namespace

ProcessIdentity ProcessIdentity::self() noexcept {
  const pid_t pid = ::getpid();
  return ProcessIdentity{pid, read_stat(pid).start_time};
}

bool ProcessIdentity::alive() const noexcept {
  if (pid <= 0) return false;
  if (::kill(pid, 0) != 0 && errno == ESRCH) return false;
  const StatLine line = read_stat(pid);
  if (!line.found) return false;
  if (line.state == 'Z' || line.state == 'X') return false;  // killed, not yet reaped
  return start_time == 0 || line.start_time == start_time;
}

}  // namespace icom::internal
