#pragma once
// The control endpoint of a running system (docs/placement.md, "Live introspection"): every
// process of a system (the launcher and each process group) answers status requests on a
// REQ-REP topic of its own, `compage.control/<host>/<process>`, over shm (0600, scoped per
// user and system) or, in a multi-host system, over DDS. `compage status` asks each of them
// and shows the whole system.

#include <sys/types.h>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <icom/domain.hpp>
#include <nlohmann/json.hpp>

#include "compage/config.hpp"
#include "compage/system.hpp"

namespace compage::runtime {

inline constexpr std::uint32_t control_magic = 0x43504743;  // "CGPC"
inline constexpr std::uint32_t control_version = 1;
inline constexpr std::size_t control_page_bytes = 32 * 1024;

enum class ControlCommand : std::uint32_t { status = 1 };

/// A request: which page of which document (a client's token names one snapshot).
struct ControlRequest {
  std::uint32_t magic = control_magic;
  std::uint32_t version = control_version;
  std::uint32_t command = static_cast<std::uint32_t>(ControlCommand::status);
  std::uint32_t page = 0;
  std::uint64_t token = 0;
};

/// A reply: one page of a JSON document, or an error message (code != 0).
struct ControlReply {
  std::uint32_t magic = control_magic;
  std::uint32_t version = control_version;
  std::int32_t code = 0;  // 0 ok; 1 bad request
  std::uint32_t page = 0;
  std::uint32_t pages = 0;
  std::uint32_t size = 0;  // bytes of text used
  std::uint64_t token = 0;
  char text[control_page_bytes] = {};
};

}  // namespace compage::runtime

ICOM_MESSAGE(compage::runtime::ControlRequest, "compage.ControlRequest");
ICOM_MESSAGE(compage::runtime::ControlReply, "compage.ControlReply");

namespace compage::runtime {

/// Which run this process belongs to: the pid of its launcher (itself, or the launcher of
/// its process group); 0 in a multi-host system, whose control topics are DDS and carry no
/// pid (one run per system and host, see run_lock.hpp). Set once, before any control topic
/// is named.
void set_control_launcher(pid_t launcher) noexcept;
pid_t control_launcher() noexcept;

/// The control topic of process `process` ("" = the main process) on `host` of the run of
/// launcher `launcher`: `compage.control/<host>/<process>/<pid>` (without `/<pid>` for 0).
/// Each run of a system has its own, so two runs that join never answer for each other.
std::string control_topic(const std::string& host, const std::string& process,
                          pid_t launcher = control_launcher());
/// The icom options of control topics of `config` (shm, or dds with hosts).
icom::TopicOptions control_options(const SystemConfig& config, const std::string& topic);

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

/// The document of one whole system: every host's processes asked (in parallel), merged.
/// On one host, the runs are those the system's lock file lists (running_launchers()); of
/// those, the runs of `config`'s instances (a .ini that joins another shows its own run).
/// Processes that do not answer are listed with "reachable": false and the reason.
nlohmann::json query_status(const SystemConfig& config, std::chrono::milliseconds timeout);

/// The human-readable view of query_status()'s document.
std::string format_status(const nlohmann::json& status);

}  // namespace compage::runtime
