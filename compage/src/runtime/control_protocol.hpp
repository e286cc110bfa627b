#pragma once
// The control protocol (docs/placement.md, "Live introspection"): every process of a running
// system (the launcher and each process group) answers status requests on a REQ-REP topic of
// its own, `compage.control/<host>/<process>/<launcher pid>`, over shm (0600, scoped per user
// and system) or, in a multi-host system, over DDS. The messages, the topic names and options.

#include <sys/types.h>

#include <cstdint>
#include <string>

#include <icom/domain.hpp>

#include "compage/config.hpp"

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

/// "main" for the main process (""), else the process group's name: the `process` of the
/// status documents and of control topics.
std::string process_label(const std::string& process);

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

}  // namespace compage::runtime
