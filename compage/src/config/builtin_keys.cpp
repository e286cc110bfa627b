#include "builtin_keys.hpp"

#include <arpa/inet.h>
#include <unistd.h>

#include <cctype>

#include <fmt/format.h>

#include "text.hpp"

namespace compage {
namespace config {
namespace {

using namespace std::chrono_literals;

const std::vector<std::string> log_levels = {"trace", "debug", "info", "warn", "error", "critical", "off"};

int cpu_count() {
  const long n = sysconf(_SC_NPROCESSORS_CONF);
  return n > 0 ? static_cast<int>(n) : 1;
}

FailurePolicy failure_policy(const Value& value) {
  return std::get<std::string>(value) == "continue" ? FailurePolicy::continue_ : FailurePolicy::stop;
}

// ---- instance keys ----------------------------------------------------------------------

bool bind_enabled(InstanceDraft& d, const Setting& s, const Value& v) {
  d.enabled = std::get<bool>(v);
  if (!d.enabled) d.validator.note_disabled(s);
  return true;
}

bool bind_replicas(InstanceDraft& d, const Setting&, const Value& v) {
  d.replicas = std::get<std::int64_t>(v);
  return true;
}

bool bind_cpu(InstanceDraft& d, const Setting& s, const Value& v) {
  bool ok = true;
  for (const auto c : std::get<IntegerList>(v)) {
    if (c >= cpu_count()) {
      d.validator.error(fmt::format("{}: [{}] cpu: CPU {} does not exist on this machine (CPUs 0-{})",
                                    d.validator.where(s), d.section.name, c, cpu_count() - 1));
      ok = false;
    }
    d.base.thread.cpus.push_back(static_cast<int>(c));
  }
  return ok;
}

bool bind_sched(InstanceDraft& d, const Setting& s, const Value& v) {
  d.sched = std::get<std::string>(v);
  d.sched_setting = &s;
  return true;
}

bool bind_priority(InstanceDraft& d, const Setting& s, const Value& v) {
  d.base.thread.priority = static_cast<int>(std::get<std::int64_t>(v));
  d.priority_setting = &s;
  return true;
}

bool bind_mlock(InstanceDraft& d, const Setting&, const Value& v) {
  d.base.thread.mlock = std::get<bool>(v);
  return true;
}

bool bind_log_level(InstanceDraft& d, const Setting&, const Value& v) {
  d.base.log_level = std::get<std::string>(v);
  return true;
}

bool bind_on_failure(InstanceDraft& d, const Setting&, const Value& v) {
  d.base.on_failure = failure_policy(v);
  return true;
}

bool bind_process(InstanceDraft& d, const Setting& s, const Value& v) {
  d.process = std::string(detail::trim(std::get<std::string>(v)));
  d.process_setting = &s;
  return true;
}

bool bind_process_per_replica(InstanceDraft& d, const Setting& s, const Value& v) {
  d.per_replica = std::get<bool>(v);
  d.per_replica_setting = &s;
  return true;
}

bool bind_host(InstanceDraft& d, const Setting& s, const Value& v) {
  const std::string name(detail::trim(std::get<std::string>(v)));
  if (name.empty()) return true;
  if (d.config.host_config(name) != nullptr) {
    d.host = name;
    return true;
  }
  std::vector<std::string> names;
  for (const auto& h : d.config.hosts) names.push_back(h.name);
  d.validator.error(
      fmt::format("{}: [{}] host = {}: no [host:{}] section{}{}", d.validator.where(s), d.section.name, name,
                  name, detail::did_you_mean(name, names),
                  names.empty() ? fmt::format("; declare it with its address: [host:{}] address = IP", name)
                                : fmt::format("; the hosts: {}", detail::join(names, ", "))));
  return false;
}

// restart, restart_backoff, max_restarts: settings of the instance's process group.
bool bind_restart(InstanceDraft& d, const Setting& s, const Value& v) {
  d.restart_settings.emplace_back(&s, v);
  return true;
}

bool set_period(InstanceDraft& d, const Setting& s, Duration period) {
  const bool first = !d.period;
  if (!first) {
    d.validator.error(
        fmt::format("{}: [{}] set either rate_hz or period, not both", d.validator.where(s), d.section.name));
  }
  d.period = period;
  return first;
}

bool bind_rate_hz(InstanceDraft& d, const Setting& s, const Value& v) {
  return set_period(d, s, Duration(static_cast<std::int64_t>(1e9 / std::get<double>(v))));
}

bool bind_period(InstanceDraft& d, const Setting& s, const Value& v) {
  return set_period(d, s, std::get<Duration>(v));
}

// ---- [host:NAME] keys ---------------------------------------------------------------------

// Why `text` is not an address a host can be reached at, "" when it is one. Only literal
// IPv4 addresses: the peers go into icom's Cyclone DDS configuration, which speaks UDP over
// IPv4, and a host name would be resolved (or fail to) only when the system starts.
std::string not_an_ipv4_address(const std::string& text) {
  in_addr v4{};
  if (::inet_pton(AF_INET, text.c_str(), &v4) == 1) return {};
  in6_addr v6{};
  if (::inet_pton(AF_INET6, text.c_str(), &v6) == 1) {
    return "is an IPv6 address; DDS between hosts runs over IPv4 here: give the host's IPv4 address";
  }
  return "is not an IPv4 address (four numbers 0-255, e.g. 10.0.0.2; host names are not accepted)";
}

// Interface names as Linux allows them (at most 15 characters, no '/' or blanks), or addresses.
std::string not_an_interface(const std::string& text) {
  if (!text.empty() &&
      (std::isdigit(static_cast<unsigned char>(text.front())) != 0 || text.find(':') != std::string::npos)) {
    return not_an_ipv4_address(text);
  }
  if (text.empty() || text.size() > 15) return "is not a network interface name (1 to 15 characters)";
  for (const char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '.' && c != '-' && c != '_') {
      return fmt::format("is not a network interface name (character '{}')", c);
    }
  }
  return {};
}

void bind_address(Validator& validator, const Section& section, const Setting& s, const Value& v,
                  HostConfig& host) {
  host.address = std::string(detail::trim(std::get<std::string>(v)));
  validator.note_host_address(host.name, validator.where(s));
  if (const auto why = not_an_ipv4_address(host.address); !host.address.empty() && !why.empty()) {
    validator.error(
        fmt::format("{}: [{}] address: '{}' {}", validator.where(s), section.name, host.address, why));
    host.address.clear();  // reported: not "needs address" again
    validator.refuse_host_address(host.name);
  }
}

void bind_interfaces(Validator& validator, const Section& section, const Setting& s, const Value& v,
                     HostConfig& host) {
  for (const auto& item : std::get<StringList>(v)) {
    if (const auto why = not_an_interface(item); !why.empty()) {
      validator.error(
          fmt::format("{}: [{}] interfaces: '{}' {}", validator.where(s), section.name, item, why));
    } else {
      host.interfaces.push_back(item);
    }
  }
}

const Schema& restart_parameters() {
  static const Schema schema{
      Parameter::string(
          "restart", "never",
          "when the process group's process ends: restart it never, on-failure (exit code not 0, "
          "or a signal) or always; needs process = NAME")
          .choices({"never", "on-failure", "always"}),
      Parameter::duration("restart_backoff", 500ms,
                          "delay before the first restart; doubles with each, at most 30s")
          .range(0, 3600),
      Parameter::integer("max_restarts", 10, "restarts before the process group stays down; 0 = no limit")
          .range(0, 1000000),
  };
  return schema;
}

}  // namespace

const std::vector<InstanceKey>& instance_keys() {
  static const std::vector<InstanceKey> keys{
      {Parameter::boolean("enabled", true, "false skips this section (still validated)"), bind_enabled},
      {Parameter::integer("replicas", 1, "number of instances, named NAME#0 .. NAME#N-1 when above 1")
           .range(1, 1024),
       bind_replicas},
      {Parameter::integers("cpu", {},
                           "CPU affinity of the instance's thread (CPUs of this machine); empty = any CPU")
           .range(0, 1023),
       bind_cpu},
      {Parameter::string("sched", "other", "scheduling policy of the thread")
           .choices({"other", "fifo", "rr"}),
       bind_sched},
      {Parameter::integer("priority", 0, "real-time priority for sched = fifo/rr").range(0, 99),
       bind_priority},
      {Parameter::boolean("mlock", false,
                          "lock the process's memory (mlockall) and prefault this thread's stack"),
       bind_mlock},
      {Parameter::string("log_level", "info", "log level of this instance (default: the system's)")
           .choices(log_levels),
       bind_log_level},
      {Parameter::string("on_failure", "stop",
                         "when this instance fails: stop the system or continue without it")
           .choices({"stop", "continue"}),
       bind_on_failure},
      {Parameter::string("process", "",
                         "process group to run in: a child process that compage run starts and supervises; "
                         "empty = a thread of the main process"),
       bind_process},
      {Parameter::boolean(
           "process_per_replica", false,
           "with replicas above 1 and process = NAME: one process per replica, NAME#0 .. NAME#N-1"),
       bind_process_per_replica},
      {Parameter::string("host", "",
                         "host to run on: a [host:NAME] section; empty = the first one (or this machine in a "
                         "system without hosts)"),
       bind_host},
      {restart_parameters()[0], bind_restart},
      {restart_parameters()[1], bind_restart},
      {restart_parameters()[2], bind_restart},
  };
  return keys;
}

const std::vector<InstanceKey>& periodic_keys() {
  static const std::vector<InstanceKey> keys{
      {Parameter::real("rate_hz", 0, "loop rate in Hz (or set period)").range(1e-6, 1e6), bind_rate_hz},
      {Parameter::duration("period", Duration{0}, "loop period (or set rate_hz)").range(1e-9, 1e6),
       bind_period},
  };
  return keys;
}

const std::vector<SystemKey>& system_keys() {
  static const std::vector<SystemKey> keys{
      {Parameter::string("name", "", "name of the system (default: the file's name)"),
       [](Validator&, SystemConfig& c, const Value& v) { c.name = std::get<std::string>(v); }},
      {Parameter::string("log_level", "info", "default log level of every instance").choices(log_levels),
       [](Validator&, SystemConfig& c, const Value& v) { c.log_level = std::get<std::string>(v); }},
      {Parameter::duration("stop_timeout", 5s, "time every instance together gets to stop").range(0, 3600),
       [](Validator&, SystemConfig& c, const Value& v) { c.stop_timeout = std::get<Duration>(v); }},
      {Parameter::duration("duration", Duration{0}, "stop after this long; 0 = until a signal or all done")
           .min(0),
       [](Validator&, SystemConfig& c, const Value& v) { c.duration = std::get<Duration>(v); }},
      {Parameter::boolean("strict_realtime", false,
                          "cpu/sched/mlock settings that cannot be applied are errors, not warnings"),
       [](Validator&, SystemConfig& c, const Value& v) { c.strict_realtime = std::get<bool>(v); }},
      {Parameter::boolean("print_statistics", true, "print each instance's loop statistics at shutdown"),
       [](Validator&, SystemConfig& c, const Value& v) { c.print_statistics = std::get<bool>(v); }},
      {Parameter::string("on_failure", "stop", "default of every instance's on_failure")
           .choices({"stop", "continue"}),
       [](Validator& r, SystemConfig&, const Value& v) { r.set_system_failure(std::get<std::string>(v)); }},
      {Parameter::boolean("join", false,
                          "this run joins a run of the same system already on this host (otherwise refused)"),
       [](Validator&, SystemConfig& c, const Value& v) { c.join = std::get<bool>(v); }},
  };
  return keys;
}

const std::vector<HostKey>& host_keys() {
  static const std::vector<HostKey> keys{
      {Parameter::string(
           "address", "",
           "IPv4 address the other hosts reach this one at (a DDS static peer; not a host name); "
           "required with two or more hosts"),
       bind_address},
      {Parameter::strings(
           "interfaces", {},
           "network interfaces (names or addresses) DDS uses on this host; empty = the one with "
           "address"),
       bind_interfaces},
  };
  return keys;
}

}  // namespace config

const Schema& builtin_instance_schema() {
  static const Schema schema = config::schema_of(config::instance_keys());
  return schema;
}

const Schema& periodic_schema() {
  static const Schema schema = config::schema_of(config::periodic_keys());
  return schema;
}

const Schema& system_schema() {
  static const Schema schema = config::schema_of(config::system_keys());
  return schema;
}

const Schema& host_schema() {
  static const Schema schema = config::schema_of(config::host_keys());
  return schema;
}

const Schema& process_schema() {
  return config::restart_parameters();
}

const Schema& topic_schema() {
  static const Schema schema{
      Parameter::boolean(
          "external", false,
          "endpoints outside this .ini file (another compage process or icom program) use this topic"),
  };
  return schema;
}

}  // namespace compage
