#pragma once
/// @file system.hpp
/// @brief Running a validated system: one thread per instance, lifecycle, shutdown, statistics.

#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <spdlog/sinks/sink.h>

#include <icom/statistics.hpp>

#include "compage/config.hpp"
#include "compage/port.hpp"
#include "compage/statistics.hpp"

namespace compage {

/// Lifecycle of an instance.
enum class InstanceState {
  created,   ///< constructed (initialised), loop not started
  running,   ///< in its loop
  stopping,  ///< asked to stop, or its loop has returned; not yet destroyed
  stopped,   ///< destroyed after a clean run
  failed,    ///< its constructor or loop threw; see InstanceStatus::error
};
const char* to_string(InstanceState state) noexcept;

/// @brief The icom::Domain name of a system: its name with what a Domain refuses turned into
/// '_' (every process of the system, and its tools, use the same).
std::string icom_domain_name(std::string_view system);

/// @brief What the calling thread does for a System, for a crash report: the instance whose
/// thread it is, and "constructor", "loop" or "destructor" (both nullptr in other threads, or
/// between those phases). Async-signal-safe: it reads two thread-local pointers.
struct ThreadActivity {
  const char* instance = nullptr;
  const char* phase = nullptr;
};
ThreadActivity current_activity() noexcept;

/// @brief A snapshot of one endpoint an instance opened.
struct PortStatus {
  std::string port;
  PortKind kind = PortKind::publisher;
  std::string topic;
  icom::Transport transport = icom::Transport::inproc;
  bool open = false;                    ///< the endpoint still exists
  icom::EndpointStatistics statistics;  ///< its counters (the last seen once closed: zero)
};

/// @brief A snapshot of one instance.
struct InstanceStatus {
  std::string name;
  std::string component;
  InstanceState state = InstanceState::created;
  std::string error;          ///< what it threw, when failed
  LoopStatistics statistics;
  std::vector<PortStatus> ports;  ///< the endpoints it opened, in order
};

/// @brief What an orderly stop found.
struct StopReport {
  std::vector<std::string> not_stopped;  ///< instances whose loop ignored the stop request
  std::vector<std::string> failed;       ///< instances that failed at any point
  bool clean() const noexcept { return not_stopped.empty() && failed.empty(); }
};

/// @brief A running system: constructs every instance in its own thread, in file order,
/// starts their loops only when all constructed, and tears them down in reverse order.
///
/// Thread-safety: all members are thread-safe; request_stop() may be called from any thread
/// (not from a signal handler: the CLI turns signals into calls from a normal thread).
class System {
 public:
  /// @param sink where the instances' loggers write (default: colour stderr).
  explicit System(SystemConfig config, spdlog::sink_ptr sink = nullptr);
  ~System();  ///< stops the system if it still runs
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  /// @brief Initialises every instance (in its thread, in file order), then starts the loops.
  /// @throws Error if an instance's constructor throws: the instances constructed before it
  /// are destroyed in reverse order and no loop is started.
  void start();

  /// Ask every instance to stop. Returns at once; stop() waits.
  void request_stop() noexcept;

  /// The instance that asked the whole system to stop (Context::request_system_stop()), the
  /// first if several did; empty when none did. A process group passes it on to its launcher,
  /// which then stops every process of the system.
  std::string system_stop_requested_by() const;

  /// @brief Waits until the system should stop: every loop has ended, a failure whose policy
  /// is `stop` happened, request_stop() was called, or the configured duration passed.
  /// @return true if that happened within `timeout`.
  bool wait_for(Duration timeout);
  void wait();

  /// @brief Orderly shutdown: stop requests to all, then in reverse start order wait for each
  /// loop to end and run its destructor, all within the configured stop timeout. Idempotent.
  StopReport stop();

  std::vector<InstanceStatus> status() const;
  /// @throws Error if there is no such instance.
  InstanceStatus status(std::string_view instance) const;
  const SystemConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace compage
