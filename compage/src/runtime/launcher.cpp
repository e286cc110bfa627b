#include "launcher.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <sys/pidfd.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "compage/error.hpp"
#include "compage/system.hpp"
#include "control.hpp"
#include "icom/shm_names.hpp"
#include "restart_rule.hpp"
#include "run_lock.hpp"
#include "signal_waiter.hpp"

namespace compage::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::string signal_name(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev != nullptr ? fmt::format("SIG{}", abbrev) : fmt::format("signal {}", sig);
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with code {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return fmt::format("was killed by signal {} ({}){}", WTERMSIG(status), signal_name(WTERMSIG(status)),
                       WCOREDUMP(status) ? ", core dumped" : "");
  }
  return fmt::format("ended with status {}", status);
}

bool failed_status(int status) { return !WIFEXITED(status) || WEXITSTATUS(status) != 0; }

// ---- the janitor ------------------------------------------------------------------------
// A process forked (without exec) before any thread exists. It outlives the launcher only
// when the launcher is killed: the launcher's children then die of PR_SET_PDEATHSIG, nobody
// leaves the shm topics they shared, and the janitor waits for those children to be gone and
// unlinks the system's segments. The launcher tells it the children's pids over a pipe
// (+pid started, -pid reaped); EOF means the launcher is gone.

// Full paths (icom::shm_segment_path): a name that is not there any more is fine.
void unlink_segments(const std::vector<std::string>& segments) {
  for (const auto& path : segments) ::unlink(path.c_str());
}

[[noreturn]] void janitor_main(int fd, const std::vector<std::string>& segments, int lock_fd,
                               const char* lock_path) {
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
    break;  // EOF: the launcher exited or was killed
  }
  const auto deadline = Clock::now() + 10s;
  while (Clock::now() < deadline &&
         std::any_of(live.begin(), live.end(), [](pid_t pid) { return process_alive(pid); })) {
    std::this_thread::sleep_for(5ms);
  }
  unlink_segments(segments);
  release_run_lock(lock_fd, lock_path);  // last: no new run starts before the segments are gone
  ::_exit(0);
}

class Janitor {
 public:
  Janitor(std::vector<std::string> segments, const RunLock* lock)
      : segments_(std::move(segments)),
        lock_fd_(lock != nullptr ? lock->fd() : -1),
        lock_path_(lock != nullptr ? lock->path() : std::string()) {
    start();
  }
  ~Janitor() {
    if (fd_ >= 0) ::close(fd_);  // EOF: it cleans up what is left and exits
    int status = 0;
    while (pid_ > 0 && ::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  Janitor(const Janitor&) = delete;
  Janitor& operator=(const Janitor&) = delete;
  void started(pid_t pid) { send(pid); }
  void reaped(pid_t pid) { send(-pid); }
  pid_t pid() const noexcept { return pid_; }

  /// If the janitor died (it is in a process group of its own, so a stray kill reaches it
  /// alone): how it ended, and it is reaped. Then restart() starts another.
  std::optional<int> ended() {
    int status = 0;
    if (pid_ <= 0 || ::waitpid(pid_, &status, WNOHANG) != pid_) return std::nullopt;
    pid_ = -1;
    return status;
  }
  /// A new janitor, told of the children `live`. Forked from a process with threads: the
  /// child only reads a pipe, sleeps and unlinks (malloc is fork-safe in glibc).
  void restart(const std::vector<pid_t>& live) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    start();
    for (const pid_t p : live) started(p);
  }

 private:
  void start() {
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
  void send(std::int32_t message) {
    if (fd_ >= 0) (void)!::write(fd_, &message, sizeof message);
  }
  std::vector<std::string> segments_;
  int lock_fd_ = -1;
  std::string lock_path_;
  pid_t pid_ = -1;
  int fd_ = -1;
};

// ---- process groups ---------------------------------------------------------------------
struct Group {
  const ProcessConfig* config = nullptr;
  pid_t pid = -1;                 // running child, or -1
  int pidfd = -1;                 // its pidfd (readable when it ends), or -1
  Clock::time_point started_at{};
  int restarts = 0;               // restarts in a row, without a stable run in between
  int total_restarts = 0;
  std::optional<Clock::time_point> restart_at;
  bool down = false;              // ended and will not be restarted
  bool failed = false;            // its last end was a failure
  std::string last_end;           // how it last ended
  int crash_fd = -1;              // the read end of its crash pipe (see crash_note), or -1
};

// "process group 'robot' (pid 12, instances a, b)"
std::string group_label(const Group& g, pid_t pid) {
  return fmt::format("process group '{}' (pid {}, instance{} {})", g.config->name, pid,
                     g.config->instances.size() == 1 ? "" : "s", fmt::join(g.config->instances, ", "));
}

// What a child that died of a signal wrote in its crash pipe (main.cpp, run-group):
// "<phase> <instance>\n" from its fatal-signal handler. Anything else is ignored.
std::string crash_note(const Group& g) {
  if (g.crash_fd < 0) return {};
  char buffer[256];
  const ssize_t n = ::read(g.crash_fd, buffer, sizeof buffer - 1);
  if (n <= 0) return {};
  const std::string_view text(buffer, static_cast<std::size_t>(n));
  const auto space = text.find(' ');
  const auto end = text.find('\n');
  if (space == std::string_view::npos || end == std::string_view::npos || end < space) return {};
  const std::string phase(text.substr(0, space));
  const std::string instance(text.substr(space + 1, end - space - 1));
  if (phase != "constructor" && phase != "loop" && phase != "destructor") return {};
  const auto& names = g.config->instances;
  if (std::find(names.begin(), names.end(), instance) == names.end()) return {};
  return fmt::format("; instance '{}' was in its {}", instance, phase);
}

// What a child that exited wrote in the same pipe (main.cpp, run-group): "stop-system
// <instance>\n" when one of its instances asked the whole system to stop. The instance's name
// if it is one of the group's, else empty.
std::string stop_request_note(const Group& g) {
  if (g.crash_fd < 0) return {};
  char buffer[256];
  const ssize_t n = ::read(g.crash_fd, buffer, sizeof buffer - 1);
  if (n <= 0) return {};
  const std::string_view text(buffer, static_cast<std::size_t>(n));
  constexpr std::string_view tag = "stop-system ";
  const auto end = text.find('\n');
  if (text.substr(0, tag.size()) != tag || end == std::string_view::npos) return {};
  const std::string instance(text.substr(tag.size(), end - tag.size()));
  const auto& names = g.config->instances;
  return std::find(names.begin(), names.end(), instance) == names.end() ? std::string() : instance;
}

pid_t spawn(const std::vector<std::string>& args, pid_t launcher, int keep_fd) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  // The child, until exec: async-signal-safe calls only.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // dies with the launcher's main thread
  if (::getppid() != launcher) ::_exit(127);  // the launcher died before prctl
  ::setpgid(0, 0);  // signals to the launcher's process group reach the launcher only
  if (keep_fd >= 0) ::fcntl(keep_fd, F_SETFD, 0);  // the crash pipe survives exec
  ::execv(argv[0], argv.data());
  ::_exit(127);
}

}  // namespace

std::string child_log_pattern(const std::string& group) {
  return "[%Y-%m-%d %H:%M:%S.%e] [" + group + "/%n] [%^%l%$] %v";
}

std::vector<std::string> owned_segments(const SystemConfig& config) {
  // icom owns the names (and the directory they are in): ask it, never rebuild them here.
  const std::string system = icom_domain_name(config.name);
  std::vector<std::string> out;
  for (const auto& topic : config.topics) {
    if (topic.options.transport != icom::Transport::shm || topic.external || !topic.used_on(config.host)) continue;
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

void remove_owned_segments(const SystemConfig& config) {
  unlink_segments(owned_segments(config));
}

int run_launcher(const SystemConfig& config, const ChildCommand& child, const RunLock* run_lock) {
  const auto segments = owned_segments(config);
  Janitor janitor(segments, run_lock);  // before any thread: it is forked

  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  sink->set_pattern(child_log_pattern("launcher"));
  auto log = std::make_shared<spdlog::logger>(config.name, sink);
  log->set_level(config.log_level == "warn" ? spdlog::level::warn : spdlog::level::from_str(config.log_level));
  log->flush_on(spdlog::level::info);
  log->info("the janitor (pid {}) removes the system's segments if this process is killed", janitor.pid());

  // The supervision loop sleeps in poll() on this eventfd (a stop signal) and on a pidfd per
  // child, so a child's death is seen at once rather than at the next tick.
  const int wake = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  struct CloseAtEnd {
    int fd;
    ~CloseAtEnd() {
      if (fd >= 0) ::close(fd);
    }
  } close_wake{wake};  // after the signal waiter is gone (declared before it)
  std::atomic<bool> stop_signalled{false};
  SignalWaiter signals(
      [&](int sig) {
        fmt::print(stderr, "compage: received {}, stopping (send it again to exit at once)\n",
                   sig == SIGINT ? "SIGINT" : "SIGTERM");
        std::fflush(stderr);
        stop_signalled.store(true);
        const std::uint64_t one = 1;
        if (wake >= 0) (void)!::write(wake, &one, sizeof one);
      },
      [&segments] { unlink_segments(segments); });  // the children die with it (PDEATHSIG)

  // The main process's own instances.
  SystemConfig main_config = config;
  std::erase_if(main_config.instances, [](const InstanceConfig& i) { return !i.process.empty(); });
  std::unique_ptr<System> main_system;
  if (!main_config.instances.empty()) {
    main_system = std::make_unique<System>(main_config, sink);
    try {
      main_system->start();
    } catch (const Error& e) {
      fmt::print(stderr, "compage: error: {}\n", e.what());
      return 2;
    }
  }

  std::vector<Group> groups;
  for (const auto& p : config.processes) {
    Group g;
    g.config = &p;
    groups.push_back(std::move(g));
  }
  const pid_t self = ::getpid();
  const auto start_group = [&](Group& g) {
    std::vector<std::string> args{child.executable, "run-group", child.file, "--group", g.config->name,
                                  "--parent-pid", std::to_string(self)};
    if (!child.host.empty()) {
      args.push_back("--host");
      args.push_back(child.host);
    }
    for (const auto& p : child.plugin_paths) {
      args.push_back("-P");
      args.push_back(p);
    }
    for (const auto& o : child.overrides) {
      args.push_back("--set");
      args.push_back(o);
    }
    args.push_back("--set");
    args.push_back("system.duration=0s");  // the launcher keeps the time
    if (g.crash_fd >= 0) ::close(g.crash_fd);
    g.crash_fd = -1;
    int crash[2] = {-1, -1};
    if (::pipe2(crash, O_CLOEXEC | O_NONBLOCK) == 0) {
      g.crash_fd = crash[0];
      args.push_back("--crash-fd");
      args.push_back(std::to_string(crash[1]));
    }
    g.pid = spawn(args, self, crash[1]);
    if (crash[1] >= 0) ::close(crash[1]);
    g.restart_at.reset();
    if (g.pid < 0) {
      log->error("process group '{}' could not be started: fork: {}", g.config->name, std::strerror(errno));
      g.down = true;
      g.failed = true;
      return;
    }
    janitor.started(g.pid);
    g.pidfd = static_cast<int>(::pidfd_open(g.pid, 0));  // -1 on old kernels: the tick still reaps
    g.started_at = Clock::now();
    log->info("process group '{}' started (pid {}): {}", g.config->name, g.pid, fmt::join(g.config->instances, ", "));
  };
  for (auto& g : groups) start_group(g);

  // The launcher's control endpoint: its own instances and its process groups.
  std::mutex groups_mutex;
  nlohmann::json groups_snapshot = nlohmann::json::array();
  const auto publish_groups = [&] {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& g : groups) {
      const char* state = g.pid > 0 ? "running" : g.down ? (g.failed ? "failed" : "stopped") : "restarting";
      out.push_back({{"name", g.config->name},
                     {"pid", g.pid > 0 ? g.pid : 0},
                     {"state", state},
                     {"restarts", g.total_restarts},
                     {"last_end", g.last_end},
                     {"instances", g.config->instances}});
    }
    const std::scoped_lock lock(groups_mutex);
    groups_snapshot = std::move(out);
  };
  publish_groups();
  std::unique_ptr<ControlServer> control;
  try {
    control = std::make_unique<ControlServer>(config, "", ProcessReport{main_system.get(), [&] {
                                                const std::scoped_lock lock(groups_mutex);
                                                return groups_snapshot;
                                              }});
  } catch (const std::exception& e) {
    log->warn("no control endpoint (`compage status` will not see this process): {}", e.what());
  }

  const auto started_at = Clock::now();
  bool stopping = false;
  std::string stop_asked_by;  // "process group 'g' (...): instance 'x'" that asked the system to stop
  const auto handle_exit = [&](Group& g, int status) {
    janitor.reaped(g.pid);
    if (g.pidfd >= 0) ::close(g.pidfd);
    g.pidfd = -1;
    const pid_t pid = g.pid;
    g.pid = -1;
    g.failed = failed_status(status);
    g.last_end = describe_status(status) + (WIFSIGNALED(status) ? crash_note(g) : std::string());
    const std::string label = group_label(g, pid);
    if (stopping) {
      g.down = true;
      return;
    }
    if (!WIFSIGNALED(status)) {
      if (const auto instance = stop_request_note(g); !instance.empty()) {
        g.down = true;  // it ended on purpose: the whole system follows, nothing restarts
        stop_asked_by = fmt::format("instance '{}' of {} asked the system to stop", instance, label);
        return;
      }
    }
    const auto policy = g.config->restart;
    const auto decision = decide_restart(*g.config, g.failed, Clock::now() - g.started_at, g.restarts);
    g.restarts = decision.restarts;
    switch (decision.action) {
      case RestartDecision::Action::stay_down:
        g.down = true;
        log->log(g.failed ? spdlog::level::err : spdlog::level::info, "{} {}; restart = {}: it stays down",
                 label, g.last_end, to_string(policy));
        return;
      case RestartDecision::Action::limit_reached:
        g.down = true;
        g.failed = true;
        log->error("{} {}; max_restarts = {} reached: it stays down", label, g.last_end,
                   g.config->max_restarts);
        return;
      case RestartDecision::Action::restart: break;
    }
    ++g.total_restarts;
    g.restart_at = Clock::now() + decision.delay;
    log->warn("{} {}; restarting it in {} ms (restart {}{})", label, g.last_end,
              std::chrono::duration_cast<std::chrono::milliseconds>(decision.delay).count(), g.restarts,
              g.config->max_restarts > 0 ? fmt::format(" of {}", g.config->max_restarts) : std::string());
  };
  const auto reap = [&](bool block) {
    for (auto& g : groups) {
      if (g.pid < 0) continue;
      int status = 0;
      const pid_t r = ::waitpid(g.pid, &status, block ? 0 : WNOHANG);
      if (r == g.pid) handle_exit(g, status);
    }
  };
  const auto main_wants_stop = [&] {
    if (!main_system) return false;
    for (const auto& s : main_system->status()) {
      if (s.state != InstanceState::failed) continue;
      const auto it = std::find_if(main_config.instances.begin(), main_config.instances.end(),
                                   [&](const InstanceConfig& i) { return i.name == s.name; });
      if (it != main_config.instances.end() && it->on_failure == FailurePolicy::stop) return true;
    }
    return false;
  };

  std::string why;
  for (;;) {
    {
      std::vector<pollfd> fds;
      if (wake >= 0) fds.push_back({wake, POLLIN, 0});
      for (const auto& g : groups) {
        if (g.pidfd >= 0) fds.push_back({g.pidfd, POLLIN, 0});
      }
      (void)::poll(fds.data(), fds.size(), 10);  // the tick: restarts due, the main system, the duration
      if (stop_signalled.load()) {
        why = "a signal";
        break;
      }
    }
    reap(false);
    if (!stop_asked_by.empty()) {
      why = stop_asked_by;
      break;
    }
    if (const pid_t dead = janitor.pid(); const auto status = janitor.ended()) {
      // Without it a kill -9 of this process would leave every segment behind.
      std::vector<pid_t> live;
      for (const auto& g : groups) {
        if (g.pid > 0) live.push_back(g.pid);
      }
      try {
        janitor.restart(live);
        log->warn("the janitor (pid {}) {}; started another (pid {})", dead, describe_status(*status),
                  janitor.pid());
      } catch (const Error& e) {
        log->error("the janitor (pid {}) {}; no other could be started: {}", dead, describe_status(*status),
                   e.what());
      }
    }
    for (auto& g : groups) {
      if (g.pid < 0 && !g.down && g.restart_at && Clock::now() >= *g.restart_at) start_group(g);
    }
    publish_groups();
    if (config.duration.count() > 0 && Clock::now() >= started_at + config.duration) {
      why = "the end of its duration";
      break;
    }
    // The main process's instances ending (a failure with on_failure = stop, a stop request
    // from a component, or every loop done) end the run, as in a one-process system.
    if (main_system && main_system->wait_for(Duration(0))) {
      why = main_wants_stop() ? "a failure in the main process (on_failure = stop)" : "the main process ended";
      break;
    }
    if (!main_system && std::all_of(groups.begin(), groups.end(), [](const Group& g) { return g.down; })) {
      why = "every process group ended";
      break;
    }
  }

  // Shutdown: SIGTERM to every child, the main instances stop meanwhile; children still
  // there after twice the stop timeout (their own loops and destructors) get SIGKILL.
  stopping = true;
  control.reset();
  log->info("stopping ({})", why);
  for (auto& g : groups) {
    if (g.pid > 0) ::kill(g.pid, SIGTERM);
  }
  StopReport report;
  if (main_system) report = main_system->stop();
  const auto deadline = Clock::now() + 2 * config.stop_timeout + 200ms;
  while (Clock::now() < deadline && std::any_of(groups.begin(), groups.end(), [](const Group& g) { return g.pid > 0; })) {
    reap(false);
    std::this_thread::sleep_for(5ms);
  }
  bool killed = false;
  for (auto& g : groups) {
    if (g.pid <= 0) continue;
    log->error("process group '{}' (pid {}) did not stop within {} ms: SIGKILL", g.config->name, g.pid,
               std::chrono::duration_cast<std::chrono::milliseconds>(2 * config.stop_timeout).count());
    ::kill(g.pid, SIGKILL);
    killed = true;
  }
  reap(true);

  bool ok = report.clean() && !killed;
  for (const auto& g : groups) {
    if (g.failed) ok = false;
    log->log(g.failed ? spdlog::level::err : spdlog::level::info, "process group '{}': {}, {} restart{}{}",
             g.config->name, g.failed ? "failed" : "stopped", g.total_restarts, g.total_restarts == 1 ? "" : "s",
             g.last_end.empty() ? "" : "; last it " + g.last_end);
  }
  if (main_system) {
    for (const auto& name : report.failed) {
      fmt::print(stderr, "compage: instance '{}' failed: {}\n", name, main_system->status(name).error);
    }
    if (!report.not_stopped.empty()) {
      std::fflush(nullptr);
      std::_Exit(1);  // a thread that would not stop is still running (see command_run)
    }
  }
  for (auto& g : groups) {
    if (g.crash_fd >= 0) ::close(g.crash_fd);
  }
  log->flush();
  return ok ? 0 : 1;
}

}  // namespace compage::runtime
