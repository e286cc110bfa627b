#include "run_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "compage/error.hpp"
#include "compage/system.hpp"
#include "icom/shm_names.hpp"

namespace compage::runtime {
namespace {

using namespace std::chrono_literals;

std::vector<pid_t> live_pids_in(int fd) {
  std::string text;
  char buffer[4096];
  ssize_t n = 0;
  off_t at = 0;
  while ((n = ::pread(fd, buffer, sizeof buffer, at)) > 0 && text.size() < (1u << 20)) {
    text.append(buffer, static_cast<std::size_t>(n));
    at += n;
  }
  std::vector<pid_t> out;
  std::istringstream lines(text);
  long pid = 0;
  while (lines >> pid) {  // a corrupt line ends the list
    const auto p = static_cast<pid_t>(pid);
    if (pid > 0 && pid < (1L << 30) && process_alive(p) && std::find(out.begin(), out.end(), p) == out.end())
      out.push_back(p);
  }
  return out;
}

bool same_file(int fd, const std::string& path) {
  struct stat a {};
  struct stat b {};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_ino == b.st_ino &&
         a.st_dev == b.st_dev;
}

}  // namespace

std::string run_lock_path(const std::string& system) {
  // Beside the system's segments, in icom's per-user directory (no other user can create a
  // file there first and keep the system from starting), named by icom.
  return icom::shm_system_file(icom_domain_name(system), "run.lock");
}

std::vector<pid_t> running_launchers(const std::string& system) {
  const int fd = ::open(run_lock_path(system).c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return {};
  auto out = live_pids_in(fd);
  ::close(fd);
  return out;
}

RunLock::RunLock(const std::string& system, bool join) : path_(run_lock_path(system)) {
  // A run that ended a moment ago may still hold the lock while its janitor cleans up: its
  // launcher is gone, so wait for it a while rather than refuse.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  for (;;) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC | O_NOFOLLOW, 0600);
    if (fd < 0) throw Error(fmt::format("cannot open the run lock {}: {}", path_, std::strerror(errno)));
    bool locked = false;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      locked = true;
      if (same_file(fd, path_)) {
        (void)!::ftruncate(fd, 0);             // the pids of runs that are gone
        if (join) (void)::flock(fd, LOCK_SH);  // others that join may come
      }
    } else if (join && ::flock(fd, LOCK_SH | LOCK_NB) == 0) {
      locked = true;
    }
    if (locked && !same_file(fd, path_)) {  // a file its last holder removed meanwhile
      ::close(fd);
      continue;
    }
    if (locked) {
      const std::string line = fmt::format("{}\n", ::getpid());
      (void)!::write(fd, line.data(), line.size());  // O_APPEND: one line, at the end
      fd_ = fd;
      return;
    }
    const auto pids = live_pids_in(fd);
    ::close(fd);
    if (!pids.empty()) {
      throw Error(fmt::format(
          "system '{}' is already running on this host (launcher pid{} {}){}; stop it first, or start this "
          "run with `--join` or `[system] join = true` if both are meant to meet",
          system, pids.size() == 1 ? "" : "s", fmt::join(pids, ", "), join ? " and does not join" : ""));
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      throw Error(
          fmt::format("system '{}': the run lock {} is still held, by no live launcher (a janitor "
                      "still cleaning up?)",
                      system, path_));
    }
    std::this_thread::sleep_for(20ms);
  }
}

void release_run_lock(int fd, const char* path) noexcept {
  if (fd < 0) return;
  // Exclusive means no other run holds it: nobody can take it between the test and unlink
  // without finding, after locking, that the file it locked is no longer the path's.
  struct stat a {};
  struct stat b {};
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0 && ::fstat(fd, &a) == 0 && ::stat(path, &b) == 0 &&
      a.st_ino == b.st_ino && a.st_dev == b.st_dev) {
    ::unlink(path);
  }
}

RunLock::~RunLock() {
  release_run_lock(fd_, path_.c_str());
  if (fd_ >= 0) ::close(fd_);
}

bool process_alive(pid_t pid) noexcept {
  if (pid <= 0) return false;
  char path[64];
  std::snprintf(path, sizeof path, "/proc/%d/stat", static_cast<int>(pid));
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  char buffer[512];
  const ssize_t n = ::read(fd, buffer, sizeof buffer - 1);
  ::close(fd);
  if (n <= 0) return false;
  buffer[n] = '\0';
  const char* paren = std::strrchr(buffer, ')');
  return paren != nullptr && paren[1] != '\0' && paren[2] != 'Z' && paren[2] != 'X';
}

}  // namespace compage::runtime
