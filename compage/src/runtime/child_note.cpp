#include "child_note.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <string_view>

#include "compage/system.hpp"

namespace compage::runtime {
namespace {

constexpr std::string_view stop_system_tag = "stop-system";

int crash_fd = -1;  // the child's end of the pipe, once install_crash_handlers() took it

bool is_phase(std::string_view word) {
  return word == "constructor" || word == "loop" || word == "destructor";
}

// A fatal signal in a process group: name the instance whose thread it hit, and what it was
// doing ("loop cam\n"). Then die of it.
void on_fatal_signal(int sig) {
  const auto activity = current_activity();
  if (crash_fd >= 0 && activity.instance != nullptr && activity.phase != nullptr) {
    char record[200];
    std::size_t n = 0;
    const auto put = [&](const char* text) {
      while (*text != '\0' && n < sizeof record - 1) record[n++] = *text++;
    };
    put(activity.phase);
    put(" ");
    put(activity.instance);
    record[n++] = '\n';
    (void)!::write(crash_fd, record, n);
  }
  // SA_RESETHAND restored the default action: raise() is delivered when this returns, and a
  // fault that returns here happens again.
  std::raise(sig);
}

}  // namespace

ChildNote read_child_note(int fd, const std::vector<std::string>& instances) {
  if (fd < 0) return {};
  char buffer[256];
  const ssize_t n = ::read(fd, buffer, sizeof buffer - 1);
  if (n <= 0) return {};
  const std::string_view text(buffer, static_cast<std::size_t>(n));
  const auto space = text.find(' ');
  const auto end = text.find('\n');
  if (space == std::string_view::npos || end == std::string_view::npos || end < space) return {};
  const std::string_view word = text.substr(0, space);
  ChildNote note;
  note.instance = std::string(text.substr(space + 1, end - space - 1));
  if (std::find(instances.begin(), instances.end(), note.instance) == instances.end()) return {};
  if (word == stop_system_tag) {
    note.kind = ChildNote::Kind::stop_system;
  } else if (is_phase(word)) {
    note.kind = ChildNote::Kind::crash;
    note.phase = std::string(word);
  } else {
    return {};
  }
  return note;
}

void install_crash_handlers(int fd) {
  if (fd < 0 || ::fcntl(fd, F_SETFD, FD_CLOEXEC) != 0) return;  // not a valid descriptor
  crash_fd = fd;
  struct sigaction action {};
  action.sa_handler = on_fatal_signal;
  action.sa_flags = SA_RESETHAND;
  sigemptyset(&action.sa_mask);
  for (const int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::sigaction(sig, &action, nullptr);
}

void note_system_stop(const std::string& instance) {
  if (crash_fd < 0) return;
  const std::string record = std::string(stop_system_tag) + " " + instance + "\n";
  (void)!::write(crash_fd, record.data(), record.size());
}

}  // namespace compage::runtime
