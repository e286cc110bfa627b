#pragma once
// Test plugins report what happened to them by appending one line per event to a file named
// by their `event_file` parameter, so a test (in-process or across processes) can check the
// order and the count of constructions, loop starts and destructions.

#include <fcntl.h>
#include <pthread.h>
#include <unistd.h>

#include <string>

namespace compage_test {

inline long current_tid() { return static_cast<long>(gettid()); }

inline std::string current_thread_name() {
  char name[32] = {};
  pthread_getname_np(pthread_self(), name, sizeof name);
  return name;
}

/// Appends `line` + '\n' with one write() on an O_APPEND descriptor: lines from several
/// threads or processes never interleave. An empty path records nothing.
inline void record_event(const std::string& path, const std::string& line) {
  if (path.empty()) return;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return;
  const std::string text = line + "\n";
  (void)!::write(fd, text.data(), text.size());
  ::close(fd);
}

}  // namespace compage_test
