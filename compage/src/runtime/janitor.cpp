#include "janitor.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "compage/error.hpp"
#include "compage/system.hpp"
#include "control_protocol.hpp"
#include "icom/shm_names.hpp"
#include "run_lock.hpp"

namespace compage::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// The pids the launcher reports until EOF (the launcher exited or was killed).
std::set<pid_t> read_children(int fd) {
  std::set<pid_t> live;
  for (;;) {
    std::int32_t message = 0;
    const ssize_t n = ::read(fd, &message, sizeof message);
    if (n == static_cast<ssize_t>(sizeof message)) {
      if (message > 0) live.insert(message);
      if (message < 0) live.erase(-message);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    return live;
  }
}

[[noreturn]] void janitor_main(int fd, const std::vector<std::string>& segments, int lock_fd,
                               const char* lock_path) {
  const std::set<pid_t> live = read_children(fd);
  const auto deadline = Clock::now() + 10s;
  while (Clock::now() < deadline &&
         std::any_of(live.begin(), live.end(), [](pid_t pid) { return process_alive(pid); })) {
    std::this_thread::sleep_for(5ms);
  }
  unlink_segments(segments);
  release_run_lock(lock_fd, lock_path);  // last: no new run starts before the segments are gone
  ::_exit(0);
}

}  // namespace

std::vector<std::string> owned_segments(const SystemConfig& config) {
  // icom owns the names (and the directory they are in): ask it, never rebuild them here.
  const std::string system = icom_domain_name(config.name);
  std::vector<std::string> out;
  for (const auto& topic : config.topics) {
    if (topic.options.transport != icom::Transport::shm || topic.external || !topic.used_on(config.host))
      continue;
    out.push_back(icom::shm_segment_path(system, topic.name));
  }
  if (config.hosts.size() <= 1) {  // control endpoints are shm too (DDS with several hosts)
    std::vector<std::string> processes{""};
    for (const auto& p : config.processes) {
      if (p.host == config.host) processes.push_back(p.name);
    }
    for (const auto& p : processes)
      out.push_back(icom::shm_segment_path(system, control_topic(config.host, p)));
  }
  return out;
}

void unlink_segments(const std::vector<std::string>& segments) noexcept {
  for (const auto& path : segments) ::unlink(path.c_str());
}

void remove_owned_segments(const SystemConfig& config) {
  unlink_segments(owned_segments(config));
}

Janitor::Janitor(std::vector<std::string> segments, const RunLock* lock)
    : segments_(std::move(segments)),
      lock_fd_(lock != nullptr ? lock->fd() : -1),
      lock_path_(lock != nullptr ? lock->path() : std::string()) {
  start();
}

Janitor::~Janitor() {
  if (fd_ >= 0) ::close(fd_);  // EOF: it cleans up what is left and exits
  int status = 0;
  while (pid_ > 0 && ::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
}

void Janitor::started(pid_t child) noexcept {
  send(child);
}
void Janitor::reaped(pid_t child) noexcept {
  send(-child);
}

std::optional<int> Janitor::ended() {
  int status = 0;
  if (pid_ <= 0 || ::waitpid(pid_, &status, WNOHANG) != pid_) return std::nullopt;
  pid_ = -1;
  return status;
}

void Janitor::restart(const std::vector<pid_t>& live) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  start();
  for (const pid_t p : live) started(p);
}

void Janitor::start() {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw Error(fmt::format("pipe: {}", std::strerror(errno)));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(fmt::format("fork: {}", std::strerror(errno)));
  }
  if (pid == 0) {
    ::close(fds[1]);
    ::setpgid(0, 0);  // a Ctrl-C to the launcher's group does not reach it
    sigset_t none;
    sigemptyset(&none);
    pthread_sigmask(SIG_SETMASK, &none, nullptr);
    signal(SIGINT, SIG_IGN);
    signal(SIGTERM, SIG_IGN);
    // It holds the run lock (the same open file) until it has cleaned up.
    janitor_main(fds[0], segments_, lock_fd_, lock_path_.c_str());
  }
  ::close(fds[0]);
  pid_ = pid;
  fd_ = fds[1];
}

void Janitor::send(std::int32_t message) noexcept {
  if (fd_ >= 0) (void)!::write(fd_, &message, sizeof message);
}

}  // namespace compage::runtime
