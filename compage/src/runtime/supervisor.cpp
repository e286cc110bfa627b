#include "supervisor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <sys/pidfd.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <thread>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "child_note.hpp"
#include "compage/error.hpp"
#include "in_process.hpp"
#include "restart_rule.hpp"

namespace compage::runtime {
namespace {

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

bool failed_status(int status) {
  return !WIFEXITED(status) || WEXITSTATUS(status) != 0;
}

long long milliseconds(Duration d) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(d).count();
}

// fork + execv of `argv`, the child dying with the launcher's main thread.
pid_t spawn_child(const std::vector<std::string>& args, pid_t launcher, int keep_fd) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  // The child, until exec: async-signal-safe calls only.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);         // dies with the launcher's main thread
  if (::getppid() != launcher) ::_exit(127);  // the launcher died before prctl
  ::setpgid(0, 0);  // signals to the launcher's process group reach the launcher only
  if (keep_fd >= 0) ::fcntl(keep_fd, F_SETFD, 0);  // the note pipe survives exec
  ::execv(argv[0], argv.data());
  ::_exit(127);
}

std::shared_ptr<spdlog::logger> launcher_log(const SystemConfig& config, const spdlog::sink_ptr& sink) {
  auto log = std::make_shared<spdlog::logger>(config.name, sink);
  log->set_level(config.log_level == "warn" ? spdlog::level::warn
                                            : spdlog::level::from_str(config.log_level));
  log->flush_on(spdlog::level::info);
  return log;
}

SystemConfig main_process_part(const SystemConfig& config) {
  SystemConfig main_config = config;
  std::erase_if(main_config.instances, [](const InstanceConfig& i) { return !i.process.empty(); });
  return main_config;
}

}  // namespace

Supervisor::OwnedFd::~OwnedFd() {
  if (fd >= 0) ::close(fd);
}

Supervisor::Supervisor(const SystemConfig& config, ChildCommand child, const RunLock* lock,
                       std::stop_token stop)
    : config_(config),
      child_(std::move(child)),
      janitor_(owned_segments(config), lock),
      sink_(std::make_shared<spdlog::sinks::stderr_color_sink_mt>()),
      log_(nullptr),
      // The supervision loop sleeps in poll() on this eventfd and on a pidfd per child, so a
      // child's death is seen at once rather than at the next tick.
      wake_{::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)},
      signals_([this](int sig) { on_stop_signal(sig); },
               [segments = owned_segments(config)] { unlink_segments(segments); }),  // children die with it
      stop_asked_(std::move(stop), [this] { on_stop_signal(0); }),
      main_config_(main_process_part(config)) {
  sink_->set_pattern(process_log_pattern("launcher"));
  log_ = launcher_log(config_, sink_);
  log_->info("the janitor (pid {}) removes the system's segments if this process is killed", janitor_.pid());
  for (const auto& p : config_.processes) {
    Group g;
    g.config = &p;
    groups_.push_back(std::move(g));
  }
}

Supervisor::~Supervisor() {
  for (auto& g : groups_) {
    if (g.note_fd >= 0) ::close(g.note_fd);
  }
}

// A stop signal (0: RunOptions::stop), from the signal waiter's thread.
void Supervisor::on_stop_signal(int sig) {
  if (sig != 0) {
    fmt::print(stderr, "compage: received {}, stopping (send it again to exit at once)\n",
               sig == SIGINT ? "SIGINT" : "SIGTERM");
    std::fflush(stderr);
  }
  stop_signalled_.store(true);
  const std::uint64_t one = 1;
  if (wake_.fd >= 0) (void)!::write(wake_.fd, &one, sizeof one);
}

int Supervisor::run() {
  start_main_system();
  for (auto& g : groups_) spawn(g);
  publish_groups();
  start_control();
  started_at_ = Clock::now();
  for (;;) {
    wait_for_event();
    if (const auto why = reason_to_stop()) return stop(*why);
  }
}

void Supervisor::start_main_system() {
  if (main_config_.instances.empty()) return;
  main_system_ = std::make_unique<System>(main_config_, sink_);
  main_system_->start();
}

// The launcher's control endpoint: its own instances and its process groups.
void Supervisor::start_control() {
  try {
    control_ = std::make_unique<ControlServer>(config_, "",
                                               ProcessReport{main_system_.get(), [this] {
                                                               const std::scoped_lock lock(groups_mutex_);
                                                               return groups_snapshot_;
                                                             }});
  } catch (const std::exception& e) {
    log_->warn("no control endpoint (`compage status` will not see this process): {}", e.what());
  }
}

void Supervisor::spawn(Group& g) {
  ChildCommand command = child_;
  command.group = g.config->name;
  command.parent_pid = ::getpid();
  command.overrides.push_back("system.duration=0s");  // the launcher keeps the time
  if (g.note_fd >= 0) ::close(g.note_fd);
  g.note_fd = -1;
  int pipe[2] = {-1, -1};
  if (::pipe2(pipe, O_CLOEXEC | O_NONBLOCK) == 0) {
    g.note_fd = pipe[0];
    command.crash_fd = pipe[1];
  }
  g.pid = spawn_child(command.to_argv(), command.parent_pid, pipe[1]);
  if (pipe[1] >= 0) ::close(pipe[1]);
  g.restart_at.reset();
  if (g.pid < 0) {
    log_->error("process group '{}' could not be started: fork: {}", g.config->name, std::strerror(errno));
    g.down = true;
    g.failed = true;
    return;
  }
  janitor_.started(g.pid);
  g.pidfd = static_cast<int>(::pidfd_open(g.pid, 0));  // -1 on old kernels: the tick still reaps
  g.started_at = Clock::now();
  log_->info("process group '{}' started (pid {}): {}", g.config->name, g.pid,
             fmt::join(g.config->instances, ", "));
}

void Supervisor::reap(bool block) {
  for (auto& g : groups_) {
    if (g.pid < 0) continue;
    int status = 0;
    if (::waitpid(g.pid, &status, block ? 0 : WNOHANG) == g.pid) on_exit(g, status);
  }
}

void Supervisor::on_exit(Group& g, int status) {
  janitor_.reaped(g.pid);
  if (g.pidfd >= 0) ::close(g.pidfd);
  g.pidfd = -1;
  // "process group 'robot' (pid 12, instances a, b)"
  const std::string label =
      fmt::format("process group '{}' (pid {}, instance{} {})", g.config->name, g.pid,
                  g.config->instances.size() == 1 ? "" : "s", fmt::join(g.config->instances, ", "));
  g.pid = -1;
  g.failed = failed_status(status);
  const ChildNote note = read_child_note(g.note_fd, g.config->instances);
  g.last_end = describe_status(status);
  if (WIFSIGNALED(status) && note.kind == ChildNote::Kind::crash) {
    g.last_end += fmt::format("; instance '{}' was in its {}", note.instance, note.phase);
  }
  if (stopping_) {
    g.down = true;
    return;
  }
  if (!WIFSIGNALED(status) && note.kind == ChildNote::Kind::stop_system) {
    g.down = true;  // it ended on purpose: the whole system follows, nothing restarts
    stop_asked_by_ = fmt::format("instance '{}' of {} asked the system to stop", note.instance, label);
    return;
  }
  schedule_restart(g, label);
}

void Supervisor::schedule_restart(Group& g, const std::string& label) {
  const auto decision = decide_restart(*g.config, g.failed, Clock::now() - g.started_at, g.restarts);
  g.restarts = decision.restarts;
  switch (decision.action) {
    case RestartDecision::Action::stay_down:
      g.down = true;
      log_->log(g.failed ? spdlog::level::err : spdlog::level::info, "{} {}; restart = {}: it stays down",
                label, g.last_end, to_string(g.config->restart));
      return;
    case RestartDecision::Action::limit_reached:
      g.down = true;
      g.failed = true;
      log_->error("{} {}; max_restarts = {} reached: it stays down", label, g.last_end,
                  g.config->max_restarts);
      return;
    case RestartDecision::Action::restart: break;
  }
  ++g.total_restarts;
  g.restart_at = Clock::now() + decision.delay;
  log_->warn("{} {}; restarting it in {} ms (restart {}{})", label, g.last_end, milliseconds(decision.delay),
             g.restarts,
             g.config->max_restarts > 0 ? fmt::format(" of {}", g.config->max_restarts) : std::string());
}

// Without a janitor a kill -9 of this process would leave every segment behind.
void Supervisor::replace_dead_janitor() {
  const pid_t dead = janitor_.pid();
  const auto status = janitor_.ended();
  if (!status) return;
  std::vector<pid_t> live;
  for (const auto& g : groups_) {
    if (g.pid > 0) live.push_back(g.pid);
  }
  try {
    janitor_.restart(live);
    log_->warn("the janitor (pid {}) {}; started another (pid {})", dead, describe_status(*status),
               janitor_.pid());
  } catch (const Error& e) {
    log_->error("the janitor (pid {}) {}; no other could be started: {}", dead, describe_status(*status),
                e.what());
  }
}

void Supervisor::start_due_restarts() {
  for (auto& g : groups_) {
    if (g.pid < 0 && !g.down && g.restart_at && Clock::now() >= *g.restart_at) spawn(g);
  }
}

// Sleeps until a child ends, a stop signal, or the tick: restarts due, the main system, the
// duration.
void Supervisor::wait_for_event() {
  std::vector<pollfd> fds;
  if (wake_.fd >= 0) fds.push_back({wake_.fd, POLLIN, 0});
  for (const auto& g : groups_) {
    if (g.pidfd >= 0) fds.push_back({g.pidfd, POLLIN, 0});
  }
  (void)::poll(fds.data(), fds.size(), 10);
}

// After an event: what ends the run, if anything; meanwhile the children are reaped and
// restarted and the janitor replaced.
std::optional<std::string> Supervisor::reason_to_stop() {
  if (stop_signalled_.load()) return "a signal";
  reap(false);
  if (!stop_asked_by_.empty()) return stop_asked_by_;
  replace_dead_janitor();
  start_due_restarts();
  publish_groups();
  if (config_.duration.count() > 0 && Clock::now() >= started_at_ + config_.duration) {
    return "the end of its duration";
  }
  // The main process's instances ending (a failure with on_failure = stop, a stop request
  // from a component, or every loop done) end the run, as in a one-process system.
  if (main_system_ && main_system_->wait_for(Duration(0))) {
    return main_failed_with_stop_policy() ? "a failure in the main process (on_failure = stop)"
                                          : "the main process ended";
  }
  if (!main_system_ && std::all_of(groups_.begin(), groups_.end(), [](const Group& g) { return g.down; })) {
    return "every process group ended";
  }
  return std::nullopt;
}

bool Supervisor::main_failed_with_stop_policy() const {
  for (const auto& s : main_system_->status()) {
    if (s.state != InstanceState::failed) continue;
    const auto& instances = main_config_.instances;
    const auto it = std::find_if(instances.begin(), instances.end(),
                                 [&](const InstanceConfig& i) { return i.name == s.name; });
    if (it != instances.end() && it->on_failure == FailurePolicy::stop) return true;
  }
  return false;
}

void Supervisor::publish_groups() {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& g : groups_) {
    const char* state = g.pid > 0 ? "running" : g.down ? (g.failed ? "failed" : "stopped") : "restarting";
    out.push_back({{"name", g.config->name},
                   {"pid", g.pid > 0 ? g.pid : 0},
                   {"state", state},
                   {"restarts", g.total_restarts},
                   {"last_end", g.last_end},
                   {"instances", g.config->instances}});
  }
  const std::scoped_lock lock(groups_mutex_);
  groups_snapshot_ = std::move(out);
}

// Shutdown: SIGTERM to every child, the main instances stop meanwhile; children still there
// after twice the stop timeout (their own loops and destructors) get SIGKILL.
int Supervisor::stop(const std::string& why) {
  stopping_ = true;
  control_.reset();
  log_->info("stopping ({})", why);
  for (auto& g : groups_) {
    if (g.pid > 0) ::kill(g.pid, SIGTERM);
  }
  StopReport report;
  if (main_system_) report = main_system_->stop();
  const bool killed = wait_for_children_or_kill();
  const bool groups_ok = report_groups();
  if (main_system_) report_main_system(report);
  log_->flush();
  return report.clean() && !killed && groups_ok ? 0 : 1;
}

// True when a child had to be killed.
bool Supervisor::wait_for_children_or_kill() {
  const auto deadline = Clock::now() + 2 * config_.stop_timeout + 200ms;
  const auto any_running = [this] {
    return std::any_of(groups_.begin(), groups_.end(), [](const Group& g) { return g.pid > 0; });
  };
  while (Clock::now() < deadline && any_running()) {
    reap(false);
    std::this_thread::sleep_for(5ms);
  }
  bool killed = false;
  for (auto& g : groups_) {
    if (g.pid <= 0) continue;
    log_->error("process group '{}' (pid {}) did not stop within {} ms: SIGKILL", g.config->name, g.pid,
                milliseconds(2 * config_.stop_timeout));
    ::kill(g.pid, SIGKILL);
    killed = true;
  }
  reap(true);
  return killed;
}

// One line per group; true when none failed.
bool Supervisor::report_groups() {
  bool ok = true;
  for (const auto& g : groups_) {
    if (g.failed) ok = false;
    log_->log(g.failed ? spdlog::level::err : spdlog::level::info, "process group '{}': {}, {} restart{}{}",
              g.config->name, g.failed ? "failed" : "stopped", g.total_restarts,
              g.total_restarts == 1 ? "" : "s", g.last_end.empty() ? "" : "; last it " + g.last_end);
  }
  return ok;
}

void Supervisor::report_main_system(const StopReport& report) {
  for (const auto& name : report.failed) {
    fmt::print(stderr, "compage: instance '{}' failed: {}\n", name, main_system_->status(name).error);
  }
  if (!report.not_stopped.empty()) {
    std::fflush(nullptr);
    std::_Exit(1);  // a thread that would not stop is still running
  }
}

}  // namespace compage::runtime
