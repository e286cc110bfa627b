#pragma once
// The launcher of a system with process groups (docs/placement.md, "How it runs"): it starts
// one child process per group (ChildCommand, no shell), runs the main process's instances
// itself, supervises the children (restart_rule.hpp) and propagates shutdown.

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include <spdlog/logger.h>
#include <nlohmann/json.hpp>

#include "child_command.hpp"
#include "compage/config.hpp"
#include "compage/system.hpp"
#include "control_server.hpp"
#include "janitor.hpp"
#include "signal_waiter.hpp"

namespace compage::runtime {

class RunLock;

/// Runs one launcher's share of a run. Thread-safety: construct, run and destroy on the main
/// thread, with no other thread started before (the janitor is forked, and PR_SET_PDEATHSIG
/// follows the forking thread).
class Supervisor {
 public:
  /// `child`: the command line every group's process gets (its group, pid and crash pipe
  /// filled in per start). `lock` (this run's, or nullptr) is held by the janitor too until
  /// it has cleaned up after this process. @throws Error when the janitor cannot be forked.
  Supervisor(const SystemConfig& config, ChildCommand child, const RunLock* lock, std::stop_token stop);
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// Until the run ends; then stops everything. Returns the exit code of `compage run`.
  /// @throws Error when an instance of the main process fails to initialise.
  int run();

 private:
  using Clock = std::chrono::steady_clock;

  // One process group and its child.
  struct Group {
    const ProcessConfig* config = nullptr;
    pid_t pid = -1;  // running child, or -1
    int pidfd = -1;  // its pidfd (readable when it ends), or -1
    Clock::time_point started_at{};
    int restarts = 0;  // restarts in a row, without a stable run in between
    int total_restarts = 0;
    std::optional<Clock::time_point> restart_at;
    bool down = false;     // ended and will not be restarted
    bool failed = false;   // its last end was a failure
    std::string last_end;  // how it last ended
    int note_fd = -1;      // the read end of its child_note pipe, or -1
  };

  void start_main_system();
  void start_control();
  void spawn(Group& group);
  void reap(bool block);
  void on_exit(Group& group, int status);
  void schedule_restart(Group& group, const std::string& label);
  void replace_dead_janitor();
  void start_due_restarts();
  void wait_for_event();
  std::optional<std::string> reason_to_stop();
  bool main_failed_with_stop_policy() const;
  void publish_groups();
  int stop(const std::string& why);
  bool wait_for_children_or_kill();
  bool report_groups();
  void report_main_system(const StopReport& report);
  void on_stop_signal(int sig);

  const SystemConfig& config_;
  ChildCommand child_;
  Janitor janitor_;  // first: forked before any thread
  std::shared_ptr<spdlog::sinks::sink> sink_;
  std::shared_ptr<spdlog::logger> log_;
  struct OwnedFd {
    int fd = -1;
    ~OwnedFd();
  };
  OwnedFd wake_;  // an eventfd: a stop signal or request wakes the supervision loop (outlives signals_)
  std::atomic<bool> stop_signalled_{false};
  SignalWaiter signals_;
  std::stop_callback<std::function<void()>> stop_asked_;
  SystemConfig main_config_;  // the instances of the main process
  std::unique_ptr<System> main_system_;
  std::vector<Group> groups_;
  std::mutex groups_mutex_;
  nlohmann::json groups_snapshot_ = nlohmann::json::array();  // for the control thread
  std::unique_ptr<ControlServer> control_;
  Clock::time_point started_at_{};
  bool stopping_ = false;
  std::string stop_asked_by_;  // "instance 'x' of process group 'g' (...) asked the system to stop"
};

}  // namespace compage::runtime
