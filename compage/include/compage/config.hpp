#pragma once
/// @file config.hpp
/// @brief A system described by an .ini file: parsed, validated, ready to run.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <icom/topic_options.hpp>

#include "compage/parameter.hpp"
#include "compage/registry.hpp"

namespace compage {

/// @brief Where a setting came from: a file and line, or the command line (line 0).
struct Origin {
  std::string file;
  int line = 0;
  std::string describe() const;  ///< "system.ini:12" or "command line (--set)"
};

/// What happens to the system when an instance fails (throws from its loop).
enum class FailurePolicy {
  stop,      ///< stop the whole system (default)
  continue_  ///< log, mark the instance failed, keep the others running
};

/// What the launcher does when a process group's process ends (see docs/placement.md).
enum class RestartPolicy {
  never,       ///< leave it down (default)
  on_failure,  ///< restart it when it exits with a code other than 0 or is killed by a signal
  always       ///< restart it whenever it ends, until the system stops
};
const char* to_string(RestartPolicy policy) noexcept;

/// Scheduling policy of an instance's thread.
enum class SchedPolicy { other, fifo, rr };

/// @brief Thread settings of one instance.
struct ThreadSettings {
  std::vector<int> cpus;                  ///< affinity; empty = any CPU
  SchedPolicy policy = SchedPolicy::other;
  int priority = 0;                       ///< 1..99 for fifo/rr
  bool mlock = false;                     ///< lock memory (process-wide) and prefault the stack
};

/// @brief One instance to run (a replica of a section).
struct InstanceConfig {
  std::string name;          ///< "relay", or "relay#0".."relay#N-1" when replicated
  std::string section;       ///< the section's instance name ("relay")
  std::string component;     ///< component type
  std::size_t replica = 0;
  std::size_t replicas = 1;
  const ComponentInfo* info = nullptr;
  ParameterSet parameters;
  ThreadSettings thread;
  Duration period{0};        ///< periodic components
  FailurePolicy on_failure = FailurePolicy::stop;
  std::string log_level;     ///< spdlog level name
  Origin origin;             ///< the section header
  /// Port name -> topic name, from `in.NAME` / `out.NAME` (outputs left unwired default to
  /// the topic `<section>/<port>`).
  std::map<std::string, std::string, std::less<>> wiring;
  /// Port name -> wait strategy, from `wait.NAME`.
  std::map<std::string, icom::WaitStrategy, std::less<>> waits;
  /// The process group it runs in (`process = NAME`, or `NAME#i` with process_per_replica);
  /// empty: a thread of the main `compage run` process.
  std::string process;
  /// The host it runs on (`host = NAME`, default the first `[host:NAME]` section); empty in a
  /// system without hosts.
  std::string host;
};

/// @brief A process group: instances that run as threads of one child process that
/// `compage run` starts (`compage run-group FILE --group NAME`) and supervises.
struct ProcessConfig {
  std::string name;                        ///< "worker", or "worker#0".. with process_per_replica
  RestartPolicy restart = RestartPolicy::never;
  Duration restart_backoff = std::chrono::milliseconds(500);  ///< first delay; doubles per restart, at most 30 s
  std::int64_t max_restarts = 10;          ///< restarts before it stays down; 0 = no limit
  std::vector<std::string> instances;      ///< instance names, file order
  Origin origin;                           ///< the first section placed in it
  std::string host;                        ///< the host it runs on (empty: no hosts)
};

/// @brief A machine of a multi-host system, from a `[host:NAME]` section. On each machine
/// `compage run FILE --host NAME` starts that machine's part; the parts talk over DDS.
struct HostConfig {
  std::string name;
  std::string address;                  ///< where the other hosts reach it: a DDS static peer
  std::vector<std::string> interfaces;  ///< what its DDS uses (names or addresses); empty: `address`
  Origin origin;
};

/// @brief A topic: its icom options, from a `[topic:NAME]` section or the defaults.
struct TopicConfig {
  std::string name;
  /// As the endpoints on SystemConfig::host use it (on the first host with an endpoint when
  /// that is empty): transport resolved, `auto` by placement (docs/placement.md).
  icom::TopicOptions options;
  bool external = false;       ///< endpoints outside this .ini (another process) share it
  Origin origin;               ///< the section, or the first port wired to it
  /// Multi-host systems: the transport the endpoints on each host use, for every host with an
  /// endpoint of this topic; empty in a system without hosts.
  std::map<std::string, icom::Transport, std::less<>> host_transports;
  /// PUB-SUB across hosts under `auto`: the writers' host reads zero-copy (inproc or shm) and
  /// its writers also publish over DDS for the readers on the other hosts.
  bool bridge_dds = false;
  /// @brief True when an endpoint of this topic runs on `host` (always in a system without hosts).
  bool used_on(std::string_view host) const;
};

/// @brief A whole validated system.
struct SystemConfig {
  std::string name = "compage";
  std::string file;                      ///< the .ini it came from
  std::string log_level = "info";
  Duration stop_timeout = std::chrono::seconds(5);
  Duration duration{0};                  ///< run time; 0 = until a signal or all done
  bool strict_realtime = false;          ///< failing cpu/priority/mlock settings are errors
  bool print_statistics = true;
  bool join = false;  ///< meets other runs of this system on this host
  std::vector<InstanceConfig> instances;
  std::vector<TopicConfig> topics;       ///< every topic a port is wired to
  std::vector<ProcessConfig> processes;  ///< process groups, in order of first use
  /// The [dds] section: how `dds` topics reach other hosts. With hosts, resolved for `host`:
  /// its interfaces, and every host's address as a static peer.
  icom::DdsSettings dds;
  std::vector<HostConfig> hosts;         ///< `[host:NAME]` sections, file order; the first is the default
  std::string host;                      ///< the host this configuration was resolved for (`--host`)
  /// @brief nullptr when there is no host `name`.
  const HostConfig* host_config(std::string_view name) const;
  /// @brief nullptr when no port uses `name`.
  const TopicConfig* topic(std::string_view name) const;
  /// @brief nullptr when there is no process group `name`.
  const ProcessConfig* process(std::string_view name) const;
};

/// @brief Options of load_system_config().
struct ConfigOptions {
  /// `section.key=value` overrides (e.g. `proc.rate_hz=10`, `system.log_level=debug`),
  /// applied as if they were in the file, validated like everything else.
  std::vector<std::string> overrides;
  /// The host to resolve for (`compage run --host NAME`): must name a `[host:NAME]` section.
  /// Empty: the whole system as seen from its first host.
  std::string host;
};

/// @brief The part of `config` that runs on `config.host`: its instances and process groups
/// (everything when the system has no hosts).
SystemConfig part_on_host(const SystemConfig& config);

/// @brief Reads, parses and validates an .ini file against the components in `registry`.
/// @throws Error listing every problem found, each with file:line and key.
SystemConfig load_system_config(const std::filesystem::path& file,
                                const ComponentRegistry& registry,
                                const ConfigOptions& options = {});

/// @brief Same, from text in memory (`name` is used in messages).
SystemConfig parse_system_config(std::string_view text, const std::string& name,
                                 const ComponentRegistry& registry,
                                 const ConfigOptions& options = {});

/// @brief Keys every instance section accepts besides the component's own parameters.
const Schema& builtin_instance_schema();
/// @brief Keys only periodic instances accept (`rate_hz`, `period`).
const Schema& periodic_schema();
/// @brief Keys of a [topic:NAME] section that compage adds to icom's (`external`).
const Schema& topic_schema();
/// @brief Keys of the [system] section.
const Schema& system_schema();
/// @brief Keys of a [process:NAME] section (the restart policy of a process group).
const Schema& process_schema();
/// @brief Keys of a [host:NAME] section.
const Schema& host_schema();

/// @brief A Markdown table of a schema (key, type and constraints, default, description), as
/// used by `compage reference` and docs/configuration.md.
std::string markdown_table(const Schema& schema);

/// @brief The reference of every built-in section and key in Markdown: what `compage reference`
/// prints before the components' parameters, and docs/configuration.md holds (generated).
std::string builtin_reference();

/// @brief " (did you mean 'x'?)" when `word` looks like a typo of a candidate, else "".
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

/// @brief The documented default section of a component, ready to paste into an .ini.
std::string default_section(const ComponentInfo& component, const std::string& instance = "");

}  // namespace compage
