#include "in_process.hpp"

#include <cstdio>
#include <memory>
#include <mutex>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include "compage/error.hpp"
#include "compage/system.hpp"
#include "control_server.hpp"
#include "signal_waiter.hpp"

namespace compage::runtime {
namespace {

// The System this process runs, shared between the main thread and the signal waiter's under
// a lock: a stop that arrives before the system exists is remembered rather than lost, and
// one that arrives while it is destroyed never reaches it.
class StopLatch {
 public:
  void set_running(System* system) {
    const std::scoped_lock lock(mutex_);
    running_ = system;
    if (running_ != nullptr && stopped_) running_->request_stop();
  }
  void stop() {
    const std::scoped_lock lock(mutex_);
    stopped_ = true;
    if (running_ != nullptr) running_->request_stop();
  }
  bool stopped() const {
    const std::scoped_lock lock(mutex_);
    return stopped_;
  }

 private:
  mutable std::mutex mutex_;
  System* running_ = nullptr;
  bool stopped_ = false;
};

std::unique_ptr<ControlServer> open_control(const System& system, const std::string& group) {
  try {
    return std::make_unique<ControlServer>(system.config(), group, ProcessReport{&system, {}});
  } catch (const std::exception& e) {
    fmt::print(stderr,
               "compage: warning: no control endpoint (`compage status` will not see this process): {}\n",
               e.what());
    return nullptr;
  }
}

void print_report(const System& system, const StopReport& report) {
  for (const auto& name : report.failed) {
    fmt::print(stderr, "compage: instance '{}' failed: {}\n", name, system.status(name).error);
  }
  for (const auto& name : report.not_stopped) {
    fmt::print(stderr, "compage: instance '{}' did not stop (its loop ignores the stop request)\n", name);
  }
}

}  // namespace

std::string process_log_pattern(const std::string& group) {
  return "[%Y-%m-%d %H:%M:%S.%e] [" + group + "/%n] [%^%l%$] %v";
}

InProcessResult run_in_process(const SystemConfig& config, const InProcessOptions& options) {
  StopLatch latch;
  // Blocks SIGINT/SIGTERM before any instance thread exists, so only the waiter sees them.
  SignalWaiter signals(
      [&](int sig) {
        // Diagnostics go to stderr, like the system's log.
        fmt::print(stderr, "compage: received {}, stopping (send it again to exit at once)\n",
                   sig == SIGINT ? "SIGINT" : "SIGTERM");
        std::fflush(stderr);
        latch.stop();
      },
      options.before_exit);
  const std::stop_callback stop_asked(options.stop, [&] { latch.stop(); });
  spdlog::sink_ptr sink;
  if (!options.group.empty()) {
    sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    sink->set_pattern(process_log_pattern(options.group));
  }
  System system(config, sink);
  latch.set_running(&system);
  try {
    system.start();
  } catch (const Error&) {
    latch.set_running(nullptr);
    // A stop signal while the instances were being constructed shuts the domain down, and
    // the constructor that was running fails with it: that is a stop, not a failure.
    if (!latch.stopped()) throw;
    fmt::print(stderr, "compage: stopped before every instance was constructed\n");
    return {};
  }
  auto control = open_control(system, options.group);  // destroyed before the system
  system.wait();
  control.reset();
  const auto report = system.stop();
  InProcessResult result;
  result.system_stop_by = system.system_stop_requested_by();
  latch.set_running(nullptr);
  print_report(system, report);
  if (!report.not_stopped.empty()) {
    // A thread that would not stop is still running: leave without running static destructors
    // (and remove what this run owns first).
    if (options.before_exit) options.before_exit();
    std::fflush(nullptr);
    std::_Exit(1);
  }
  result.exit_code = report.clean() ? 0 : 1;
  return result;
}

}  // namespace compage::runtime
