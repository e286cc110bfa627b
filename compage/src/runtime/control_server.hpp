#pragma once
// The control endpoint of one process: a thread that answers `compage status` with the
// process's instances (and, in the launcher, its process groups), see control_protocol.hpp.

#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include <icom/domain.hpp>
#include <nlohmann/json.hpp>

#include "compage/config.hpp"
#include "compage/system.hpp"
#include "control_protocol.hpp"

namespace compage::runtime {

/// What a process reports: its instances (from its System, if any) and, in the launcher, its
/// process groups.
struct ProcessReport {
  const System* system = nullptr;
  std::function<nlohmann::json()> groups;  ///< the launcher's groups; empty elsewhere
};

/// Serves one process's control topic on a thread of its own until destroyed.
/// Thread-safety: construct and destroy from one thread.
class ControlServer {
 public:
  /// @throws icom::Error when the topic cannot be opened.
  ControlServer(const SystemConfig& config, std::string process, ProcessReport report);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

 private:
  void serve();
  void sample_rates();
  nlohmann::json render();
  ControlReply answer(const ControlRequest& request);

  const SystemConfig& config_;
  std::string process_;
  ProcessReport report_;
  std::chrono::steady_clock::time_point started_;
  icom::Domain domain_;
  icom::Replier<ControlRequest, ControlReply> replier_;
  // What follows belongs to the serving thread.
  std::chrono::steady_clock::time_point window_start_;
  nlohmann::json window_counters_;  // "instance/port" -> [messages, bytes] at window_start_
  nlohmann::json rates_;            // "instance/port" -> [messages/s, bytes/s], last window
  std::string document_;            // the rendered document of token_, for its later pages
  std::uint64_t token_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace compage::runtime
