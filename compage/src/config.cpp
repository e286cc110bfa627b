#include "compage/config.hpp"

#include <arpa/inet.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <set>

#include <fmt/format.h>

#include <icom/error.hpp>

#include "compage/error.hpp"
#include "ini_document.hpp"
#include "text.hpp"

namespace compage {

using namespace std::chrono_literals;

std::string Origin::describe() const {
  return line > 0 ? fmt::format("{}:{}", file, line) : std::string("command line (--set)");
}

namespace {

int cpu_count() {
  const long n = sysconf(_SC_NPROCESSORS_CONF);
  return n > 0 ? static_cast<int>(n) : 1;
}

const std::vector<std::string> log_levels = {"trace", "debug", "info", "warn", "error", "critical", "off"};

bool is_instance_name(std::string_view name) {
  if (name.empty()) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
  });
}

bool is_topic_name(std::string_view name) {
  if (name.empty() || name.size() > 200) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '/' || c == '.';
  });
}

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
    if (const auto why = not_an_ipv4_address(text); !why.empty()) return why;
    return {};
  }
  if (text.empty() || text.size() > 15) return "is not a network interface name (1 to 15 characters)";
  for (const char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '.' && c != '-' && c != '_') {
      return fmt::format("is not a network interface name (character '{}')", c);
    }
  }
  return {};
}

icom::Pattern pattern_of(PortKind kind) {
  switch (kind) {
    case PortKind::publisher:
    case PortKind::subscriber: return icom::Pattern::pub_sub;
    case PortKind::pusher:
    case PortKind::puller: return icom::Pattern::push_pull;
    case PortKind::requester:
    case PortKind::replier: return icom::Pattern::req_rep;
  }
  return icom::Pattern::pub_sub;
}

std::vector<std::string> split_keys(std::string_view text) {
  std::vector<std::string> keys;
  std::string current;
  for (const char c : text) {
    if (c == ',' || c == ' ') {
      if (!current.empty()) keys.push_back(current);
      current.clear();
    } else {
      current += c;
    }
  }
  if (!current.empty()) keys.push_back(current);
  return keys;
}

std::vector<std::string> icom_option_keys() { return split_keys(icom::option_keys()); }

// One key=value with where it came from; overrides from the command line carry their text.
struct Setting {
  std::string key;
  std::string value;
  int line = 0;
  std::string override_text;
};

struct Section {
  std::string name;
  int line = 0;
  std::vector<Setting> settings;
};

// Where one replica of an instance runs.
struct Placement {
  std::string instance;
  std::string process;  // "" = the main process of its host
  std::string host;     // "" = a system without hosts
};

// A port wired to a topic.
struct TopicUse {
  std::string section;
  std::string port;
  PortKind kind;
  std::string type;
  std::string where;
  std::vector<Placement> placed;  // each replica
};

class Validator {
 public:
  Validator(std::string file, const ComponentRegistry& registry) : file_(std::move(file)), registry_(registry) {}

  std::string where(const Setting& s) const {
    return s.line > 0 ? fmt::format("{}:{}", file_, s.line) : fmt::format("command line (--set {})", s.override_text);
  }
  std::string where(const Section& s) const { return fmt::format("{}:{}", file_, s.line); }
  void error(std::string message) { errors_.push_back(std::move(message)); }
  const std::vector<std::string>& errors() const { return errors_; }

  // Parses a key against a schema; reports and returns nullopt on failure.
  std::optional<Value> parse(const Section& section, const Setting& s, const Parameter& p) {
    try {
      return p.parse(s.value);
    } catch (const Error& e) {
      error(fmt::format("{}: [{}] {}: {}", where(s), section.name, s.key, e.what()));
      return std::nullopt;
    }
  }

  void apply_overrides(std::vector<Section>& sections, const std::vector<std::string>& overrides) {
    for (const auto& text : overrides) {
      const auto eq = text.find('=');
      const auto dot = text.find('.');
      if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq) {
        error(fmt::format("command line: --set '{}' must look like instance.key=value (or system.key=value)", text));
        continue;
      }
      const std::string target(detail::trim(std::string_view(text).substr(0, dot)));
      const std::string key(detail::trim(std::string_view(text).substr(dot + 1, eq - dot - 1)));
      const std::string value(detail::trim(std::string_view(text).substr(eq + 1)));
      Section* found = nullptr;
      std::vector<std::string> targets;
      for (auto& section : sections) {
        const auto colon = section.name.find(':');
        const std::string instance = colon == std::string::npos ? section.name : section.name.substr(colon + 1);
        targets.push_back(instance);
        if (section.name == target || instance == target) found = &section;
      }
      if (found == nullptr && (target == "system" || target == "dds")) {
        sections.insert(sections.begin(), Section{target, 0, {}});
        found = &sections.front();
      }
      if (found == nullptr) {
        error(fmt::format("command line: --set '{}': no instance '{}' in {}{}", text, target, file_,
                          detail::did_you_mean(target, targets)));
        continue;
      }
      auto it = std::find_if(found->settings.begin(), found->settings.end(),
                             [&](const Setting& s) { return s.key == key; });
      if (it != found->settings.end()) {
        it->value = value;
        it->line = 0;
        it->override_text = text;
      } else {
        found->settings.push_back({key, value, 0, text});
      }
    }
  }

  void unknown_key(const Section& section, const Setting& s, const std::vector<const Schema*>& schemas,
                   const std::string& extra = "") {
    std::vector<std::string> known;
    for (const auto* schema : schemas) {
      for (const auto& p : *schema) known.push_back(p.name());
    }
    error(fmt::format("{}: [{}] unknown key '{}'{}{}", where(s), section.name, s.key,
                      detail::did_you_mean(s.key, known), extra));
  }

  void read_system(const Section& section, SystemConfig& config) {
    const Schema& schema = system_schema();
    for (const auto& s : section.settings) {
      const auto it = std::find_if(schema.begin(), schema.end(), [&](const Parameter& p) { return p.name() == s.key; });
      if (it == schema.end()) {
        unknown_key(section, s, {&schema});
        continue;
      }
      const auto value = parse(section, s, *it);
      if (!value) continue;
      if (s.key == "name") config.name = std::get<std::string>(*value);
      if (s.key == "log_level") config.log_level = std::get<std::string>(*value);
      if (s.key == "stop_timeout") config.stop_timeout = std::get<Duration>(*value);
      if (s.key == "duration") config.duration = std::get<Duration>(*value);
      if (s.key == "strict_realtime") config.strict_realtime = std::get<bool>(*value);
      if (s.key == "print_statistics") config.print_statistics = std::get<bool>(*value);
      if (s.key == "join") config.join = std::get<bool>(*value);
      if (s.key == "on_failure") system_failure_ = std::get<std::string>(*value);
    }
  }

  // [dds]: every key goes through icom::set_dds_option (icom::DdsSettings).
  void read_dds(const Section& section, SystemConfig& config) {
    const auto known = split_keys(icom::dds_option_keys());
    for (const auto& s : section.settings) {
      if (std::find(known.begin(), known.end(), s.key) == known.end()) {
        error(fmt::format("{}: [dds] unknown key '{}'{}; [dds] keys: {}", where(s), s.key,
                          detail::did_you_mean(s.key, known), detail::join(known, ", ")));
        continue;
      }
      try {
        icom::set_dds_option(config.dds, s.key, detail::trim(s.value));
      } catch (const icom::Error& e) {
        error(fmt::format("{}: [dds] {}: {}", where(s), s.key, e.what()));
      }
    }
    try {
      config.dds.validate();
    } catch (const icom::Error& e) {
      error(fmt::format("{}: [dds] {}", where(section), e.what()));
    }
  }

  // [host:NAME]: a machine of a multi-host system. Read before the instances: the first host is
  // the default of instances without `host =`.
  void read_host(const Section& section, SystemConfig& config) {
    const std::string name = section.name.substr(section.name.find(':') + 1);
    if (!is_instance_name(name)) {
      error(fmt::format("{}: [{}] host name '{}' must be letters, digits, '_' or '-'", where(section), section.name,
                        name));
      return;
    }
    HostConfig host;
    host.name = name;
    host.origin = {file_, section.line};
    const Schema& schema = host_schema();
    for (const auto& s : section.settings) {
      const auto it = std::find_if(schema.begin(), schema.end(), [&](const Parameter& p) { return p.name() == s.key; });
      if (it == schema.end()) {
        unknown_key(section, s, {&schema});
        continue;
      }
      const auto value = parse(section, s, *it);
      if (!value) continue;
      if (s.key == "address") {
        host.address = std::string(detail::trim(std::get<std::string>(*value)));
        host_address_lines_[name] = where(s);
        if (const auto why = not_an_ipv4_address(host.address); !host.address.empty() && !why.empty()) {
          error(fmt::format("{}: [{}] address: '{}' {}", where(s), section.name, host.address, why));
          host.address.clear();  // reported: not "needs address" again
          host_address_refused_.insert(name);
        }
      }
      if (s.key == "interfaces") {
        for (const auto& item : std::get<StringList>(*value)) {
          if (const auto why = not_an_interface(item); !why.empty()) {
            error(fmt::format("{}: [{}] interfaces: '{}' {}", where(s), section.name, item, why));
          } else {
            host.interfaces.push_back(item);
          }
        }
      }
    }
    config.hosts.push_back(std::move(host));
  }

  // With hosts: every host is reachable, and the configuration is resolved for one of them.
  void check_hosts(SystemConfig& config, const std::string& selected) {
    if (config.hosts.size() > 1) {
      std::map<std::string, std::string> by_address;
      for (const auto& host : config.hosts) {
        if (host.address.empty() && host_address_refused_.count(host.name) != 0) continue;
        if (host.address.empty()) {
          error(fmt::format("{}: [host:{}] needs address = IP (how the other {} host{} reach it over DDS)",
                            host.origin.describe(), host.name, config.hosts.size() - 1,
                            config.hosts.size() == 2 ? "" : "s"));
          continue;
        }
        const auto [it, fresh] = by_address.emplace(host.address, host.name);
        if (!fresh) {
          error(fmt::format("{}: [host:{}] address {} is also the address of host '{}'", host_address_lines_[host.name],
                            host.name, host.address, it->second));
        }
      }
    }
    if (selected.empty()) {
      if (!config.hosts.empty()) config.host = config.hosts.front().name;
      return;
    }
    if (config.hosts.empty()) {
      error(fmt::format("--host {}: {} declares no hosts (add [host:{}] sections, see docs/placement.md)", selected,
                        file_, selected));
      return;
    }
    if (config.host_config(selected) == nullptr) {
      std::vector<std::string> names;
      for (const auto& host : config.hosts) names.push_back(host.name);
      error(fmt::format("--host {}: {} has no [host:{}]{}; its hosts: {}", selected, file_, selected,
                        detail::did_you_mean(selected, names), detail::join(names, ", ")));
      return;
    }
    config.host = selected;
  }

  // The DDS settings of the selected host: its interfaces, every host's address as a peer
  // (its own too: the other processes of this host are found the same way).
  void resolve_dds(SystemConfig& config) {
    const HostConfig* host = config.host_config(config.host);
    if (host == nullptr || config.hosts.size() < 2 || !config.dds.config.empty()) return;
    if (!host->interfaces.empty()) {
      config.dds.interfaces = host->interfaces;
    } else if (config.dds.interfaces.empty()) {
      config.dds.interfaces = {host->address};
    }
    for (const auto& h : config.hosts) {
      if (std::find(config.dds.peers.begin(), config.dds.peers.end(), h.address) == config.dds.peers.end()) {
        config.dds.peers.push_back(h.address);
      }
    }
  }

  // [process:NAME]: the restart policy of a process group.
  void read_process_section(const Section& section) {
    const std::string name = section.name.substr(section.name.find(':') + 1);
    if (!is_instance_name(name)) {
      error(fmt::format("{}: [{}] process name '{}' must be letters, digits, '_' or '-'", where(section),
                        section.name, name));
      return;
    }
    auto& group = groups_[name];
    group.section_line = section.line;
    const Schema& schema = process_schema();
    for (const auto& s : section.settings) {
      const auto it = std::find_if(schema.begin(), schema.end(), [&](const Parameter& p) { return p.name() == s.key; });
      if (it == schema.end()) {
        unknown_key(section, s, {&schema});
        continue;
      }
      if (auto v = parse(section, s, *it)) set_group_key(group, s.key, *v, where(s), section.name);
    }
  }

  struct GroupKey {
    Value value;
    std::string where;
    std::string section;
  };
  struct Group {
    int section_line = 0;              // its [process:NAME] section, 0: none
    bool used = false;
    std::map<std::string, GroupKey> keys;  // restart, restart_backoff, max_restarts
    std::map<std::string, std::string> hosts;  // host -> the first section placing it there
  };

  // A restart key given for a group by its section or by one of its instances; two places
  // giving different values are an error naming both.
  void set_group_key(Group& group, const std::string& key, const Value& value, const std::string& at,
                     const std::string& section) {
    const auto it = group.keys.find(key);
    if (it != group.keys.end() && format_value(it->second.value) != format_value(value)) {
      error(fmt::format("{}: [{}] {} = {} conflicts with {} = {} for the same process group at {} ([{}])", at,
                        section, key, format_value(value), key, format_value(it->second.value), it->second.where,
                        it->second.section));
      return;
    }
    group.keys[key] = {value, at, section};
  }

  // `in.PORT`, `out.PORT` (the topic) and `wait.PORT` (the endpoint's wait strategy).
  bool read_port_key(const Section& section, const Setting& s, const std::string& prefix, const std::string& name,
                     const ComponentInfo& info, InstanceConfig& base) {
    const Port* port = nullptr;
    std::vector<std::string> names;
    for (const auto& p : *info.ports) {
      names.push_back(p.name);
      if (p.name == name) port = &p;
    }
    if (port == nullptr) {
      std::vector<std::string> listed;
      for (const auto& p : *info.ports) listed.push_back(fmt::format("{} ({})", p.name, to_string(p.kind)));
      error(fmt::format("{}: [{}] {}: component '{}' has no port '{}'{}; its ports: {}", where(s), section.name,
                        s.key, info.name, name, detail::did_you_mean(name, names),
                        listed.empty() ? std::string("none") : detail::join(listed, ", ")));
      return false;
    }
    if (prefix == "wait") {
      try {
        base.waits[name] = icom::parse_wait_strategy(detail::trim(s.value));
      } catch (const icom::Error& e) {
        error(fmt::format("{}: [{}] {}: {}", where(s), section.name, s.key, e.what()));
        return false;
      }
      return true;
    }
    if ((prefix == "out") != is_output(port->kind)) {
      error(fmt::format("{}: [{}] {}: port '{}' is {} {}; wire it with {}.{}", where(s), section.name, s.key, name,
                        is_output(port->kind) ? "an output," : "an input,", to_string(port->kind),
                        is_output(port->kind) ? "out" : "in", name));
      return false;
    }
    const std::string topic(detail::trim(s.value));
    if (!is_topic_name(topic)) {
      error(fmt::format("{}: [{}] {}: '{}' is not a topic name (letters, digits, '/', '_', '-', '.')", where(s),
                        section.name, s.key, topic));
      return false;
    }
    base.wiring[name] = topic;
    wired_lines_[section.name + "\n" + name] = where(s);
    return true;
  }

  std::string where_wired(const Section& section, const std::string& port) const {
    const auto it = wired_lines_.find(section.name + "\n" + port);
    return it != wired_lines_.end() ? it->second : where(section) + " (default topic)";
  }

  void read_topic(const Section& section) {
    const std::string name = section.name.substr(section.name.find(':') + 1);
    if (!is_topic_name(name)) {
      error(fmt::format("{}: [{}] '{}' is not a topic name (letters, digits, '/', '_', '-', '.')", where(section),
                        section.name, name));
      return;
    }
    TopicSection& topic = topic_sections_[name];
    topic.line = section.line;
    topic.config.name = name;
    topic.config.options.name = name;
    topic.config.origin = {file_, section.line};
    std::vector<std::string> known;
    for (const auto& p : topic_schema()) known.push_back(p.name());
    for (const auto& key : icom_option_keys()) known.push_back(key);
    for (const auto& s : section.settings) {
      if (s.key == "external") {
        if (const auto v = parse(section, s, topic_schema().front())) topic.config.external = std::get<bool>(*v);
        continue;
      }
      if (std::find(known.begin(), known.end(), s.key) == known.end()) {
        error(fmt::format("{}: [{}] unknown key '{}'{}; topic keys: {}", where(s), section.name, s.key,
                          detail::did_you_mean(s.key, known), detail::join(known, ", ")));
        continue;
      }
      try {
        // The key alone, on the defaults, first: a value out of range is reported at its own
        // line (TopicOptions::validate() in check_topics() only knows the section).
        icom::TopicOptions alone;
        alone.name = name;
        icom::set_option(alone, s.key, s.value);
        alone.validate();
        icom::set_option(topic.config.options, s.key, s.value);
        if (s.key == "transport") topic.transport_line = s.line;
        if (s.key == "policy") topic.policy_line = s.line;
      } catch (const icom::Error& e) {
        error(fmt::format("{}: [{}] {}: {}", where(s), section.name, s.key, e.what()));
      }
    }
  }

  // `auto` from the placement of the endpoints: one process inproc, several shm, several hosts
  // DDS, or (PUB-SUB whose writers are all on one host) zero copy on the writers' host bridged
  // to DDS for the readers elsewhere. An explicit transport that cannot reach every endpoint
  // is an error naming two endpoints it cannot connect.
  void resolve_transport(TopicConfig& topic, const std::vector<TopicUse>& uses, const std::string& section_text,
                         const SystemConfig& config) {
    struct End {
      const TopicUse* use;
      const Placement* at;
    };
    std::vector<End> ends;
    std::set<std::string> hosts;
    std::set<std::string> writer_hosts;
    for (const auto& u : uses) {
      for (const auto& at : u.placed) {
        ends.push_back({&u, &at});
        hosts.insert(at.host);
        if (is_output(u.kind)) writer_hosts.insert(at.host);
      }
    }
    if (ends.empty()) return;
    const auto in = [&](const Placement& at) {
      std::string where = at.process.empty() ? std::string("the main process") : fmt::format("process '{}'", at.process);
      if (!at.host.empty()) where += fmt::format(" on host '{}'", at.host);
      return where;
    };
    const auto section = topic_sections_.find(topic.name);
    const std::string at_transport = section != topic_sections_.end() && section->second.transport_line > 0
                                         ? fmt::format("{}:{}: [topic:{}]", file_, section->second.transport_line,
                                                       topic.name)
                                         : section_text;
    const auto cannot_connect = [&](const End& a, const End& b, const std::string& why, const std::string& use) {
      error(fmt::format("{} transport = {} cannot connect instance '{}' ({} '{}', in {}) and instance '{}' ({} '{}', "
                        "in {}): {}; use {}",
                        at_transport, icom::to_string(topic.options.transport), a.at->instance, to_string(a.use->kind),
                        a.use->port, in(*a.at), b.at->instance, to_string(b.use->kind), b.use->port, in(*b.at), why,
                        use));
    };
    // The local transport of the endpoints on one host: several processes need shm.
    const auto local_on = [&](const std::string& host, bool report) {
      const End* first = nullptr;
      for (const auto& e : ends) {
        if (e.at->host != host) continue;
        if (first == nullptr) {
          first = &e;
        } else if (e.at->process != first->at->process) {
          if (topic.options.transport == icom::Transport::inproc && !topic.external && report) {
            cannot_connect(*first, e, "they run in different processes", "shm or auto");
          }
          return icom::Transport::shm;
        }
      }
      return topic.external ? icom::Transport::shm : icom::Transport::inproc;
    };
    const icom::Transport requested = topic.options.transport;
    if (hosts.size() <= 1) {
      const icom::Transport local = local_on(*hosts.begin(), true);
      if (requested == icom::Transport::automatic) topic.options.transport = local;
      if (!hosts.begin()->empty()) topic.host_transports[*hosts.begin()] = topic.options.transport;
    } else {
      if (requested == icom::Transport::inproc || requested == icom::Transport::shm) {
        const End& a = ends.front();
        const End& b = *std::find_if(ends.begin(), ends.end(), [&](const End& e) { return e.at->host != a.at->host; });
        cannot_connect(a, b, "they run on different hosts", "dds or auto");
      }
      const bool bridge = requested == icom::Transport::automatic && pattern_of(uses.front().kind) == icom::Pattern::pub_sub &&
                          writer_hosts.size() == 1 &&
                          std::any_of(ends.begin(), ends.end(), [&](const End& e) {
                            return !is_output(e.use->kind) && e.at->host == *writer_hosts.begin();
                          });
      for (const auto& host : hosts) topic.host_transports[host] = icom::Transport::dds;
      if (bridge) {
        topic.host_transports[*writer_hosts.begin()] = local_on(*writer_hosts.begin(), false);
        topic.bridge_dds = true;
      }
      if (requested == icom::Transport::automatic) topic.options.transport = icom::Transport::dds;
    }
    if (topic.host_transports.empty()) return;
    const auto here = topic.host_transports.find(config.host);
    if (here != topic.host_transports.end()) {
      topic.options.transport = here->second;
      return;
    }
    for (const auto& h : config.hosts) {
      if (const auto it = topic.host_transports.find(h.name); it != topic.host_transports.end()) {
        topic.options.transport = it->second;
        return;
      }
    }
  }

  // Every topic: one pattern, one message type, a writer for every reader, a transport that
  // can reach all its endpoints.
  void check_topics(SystemConfig& config) {
    for (const auto& [name, uses] : topic_uses_) {
      TopicConfig topic;
      if (const auto it = topic_sections_.find(name); it != topic_sections_.end()) {
        topic = it->second.config;
      } else {
        topic.name = name;
        topic.options.name = name;
        topic.origin = {file_, 0};
      }
      const std::string section_text = topic_sections_.count(name) != 0
                                           ? fmt::format("[topic:{}] ({}:{})", name, file_, topic.origin.line)
                                           : fmt::format("topic '{}'", name);
      const auto describe = [](const TopicUse& u) {
        return fmt::format("{} '{}' of [{}] ({})", to_string(u.kind), u.port, u.section, u.where);
      };
      bool consistent = true;
      for (const auto& u : uses) {
        if (pattern_of(u.kind) != pattern_of(uses.front().kind)) {
          error(fmt::format("{}: mixes patterns: {} and {}", section_text, describe(uses.front()), describe(u)));
          consistent = false;
          break;
        }
      }
      for (const auto& u : uses) {
        if (consistent && u.type != uses.front().type) {
          error(fmt::format("{}: carries two message types: '{}' from {} and '{}' from {}", section_text,
                            uses.front().type, describe(uses.front()), u.type, describe(u)));
          consistent = false;
        }
      }
      const bool has_writer = std::any_of(uses.begin(), uses.end(), [](const TopicUse& u) { return is_output(u.kind); });
      const bool has_reader = std::any_of(uses.begin(), uses.end(), [](const TopicUse& u) { return !is_output(u.kind); });
      if (consistent && !has_writer && !topic.external) {
        const auto& reader = *std::find_if(uses.begin(), uses.end(), [](const TopicUse& u) { return !is_output(u.kind); });
        error(fmt::format("{}: {} has no {} in this system; if another process provides it, add "
                          "[topic:{}] with external = true",
                          section_text, describe(reader),
                          reader.kind == PortKind::replier ? "requester" : "publisher or pusher", name));
      }
      if (consistent && uses.front().kind == PortKind::requester && !has_reader && !topic.external) {
        error(fmt::format("{}: {} has no replier in this system; if another process replies, add "
                          "[topic:{}] with external = true",
                          section_text, describe(uses.front()), name));
      }
      resolve_transport(topic, uses, section_text, config);
      if (topic.options.transport == icom::Transport::inproc && topic.external) {
        error(fmt::format("{}: transport = inproc cannot reach endpoints outside this process (external = true); "
                          "use shm or auto", section_text));
      }
      topic.options.pattern = pattern_of(uses.front().kind);
      if (topic.options.pattern == icom::Pattern::req_rep) {
        // A request is not "the latest state": overwriting a queued one would make its
        // requester time out for nothing. Requests wait for room instead.
        const auto section = topic_sections_.find(name);
        if (section != topic_sections_.end() && section->second.policy_line > 0 &&
            topic.options.policy == icom::Policy::keep_latest) {
          error(fmt::format("{}:{}: [topic:{}] policy = keep_latest would drop queued requests of this REQ-REP "
                            "topic; use policy = block (the default for REQ-REP)",
                            file_, section->second.policy_line, name));
        }
        topic.options.policy = icom::Policy::block;
      }
      try {
        topic.options.validate();
      } catch (const icom::Error& e) {
        error(fmt::format("{}: {}", section_text, e.what()));
      }
      config.topics.push_back(std::move(topic));
    }
    for (const auto& [name, section] : topic_sections_) {
      if (topic_uses_.count(name) != 0 || disabled_topic_uses_.count(name) != 0) continue;
      std::vector<std::string> used;
      for (const auto& [topic_name, uses] : topic_uses_) used.push_back(topic_name);
      error(fmt::format("{}:{}: [topic:{}] no port is wired to this topic{}", file_, section.line, name,
                        detail::did_you_mean(name, used)));
    }
  }

  void read_instance(const Section& section, SystemConfig& config) {
    const auto colon = section.name.find(':');
    const std::string type = section.name.substr(0, colon);
    const std::string instance = section.name.substr(colon + 1);
    bool ok = true;
    if (!is_instance_name(instance)) {
      error(fmt::format("{}: [{}] instance name '{}' must be letters, digits, '_' or '-'", where(section),
                        section.name, instance));
      ok = false;
    }
    if (const auto previous = instance_lines_.find(instance); previous != instance_lines_.end()) {
      error(fmt::format("{}: [{}] duplicate instance name '{}' (first defined at {}:{})", where(section),
                        section.name, instance, file_, previous->second));
      ok = false;
    } else {
      instance_lines_[instance] = section.line;
    }
    const ComponentInfo* info = registry_.find(type);
    if (info == nullptr) {
      auto candidates = registry_.names();
      for (const char* kind : {"topic", "process", "host"}) candidates.emplace_back(kind);
      std::string message = fmt::format("{}: [{}] unknown component '{}'{}", where(section), section.name,
                                        type, detail::did_you_mean(type, candidates));
      if (registry_.names().empty()) message += "; no plugins were found (see `compage list`, --plugin-path)";
      if (const auto searched = registry_.search_path(); !searched.empty()) {
        std::vector<std::string> dirs;
        for (const auto& dir : searched) dirs.push_back(dir.string());
        message += fmt::format(
            "\n  note: plugin path searched: {}; add the folder of its plugin with -P DIR or "
            "COMPAGE_PLUGIN_PATH",
            detail::join(dirs, ", "));
      }
      for (const auto& failure : registry_.failures()) {
        message += fmt::format("\n  note: a plugin failed to load: {}", failure.message);
      }
      error(message);
      return;  // its keys cannot be checked without a schema
    }

    InstanceConfig base;
    base.section = instance;
    base.component = type;
    base.info = info;
    base.origin = {file_, section.line};
    base.log_level = config.log_level;
    base.on_failure = system_failure_ == "continue" ? FailurePolicy::continue_ : FailurePolicy::stop;
    bool enabled = true;
    std::int64_t replicas = 1;
    std::optional<Duration> period;
    std::string sched = "other";
    const Setting* priority_setting = nullptr;
    const Setting* sched_setting = nullptr;
    std::string process;
    const Setting* process_setting = nullptr;
    const Setting* per_replica_setting = nullptr;
    bool per_replica = false;
    std::vector<std::pair<const Setting*, Value>> restart_settings;
    std::string host = config.hosts.empty() ? std::string() : config.hosts.front().name;

    const Schema& builtins = builtin_instance_schema();
    const Schema& periodic = periodic_schema();
    const Schema& params = *info->schema;
    std::set<std::string> given;
    std::set<std::string> invalid;  // given but refused: already reported, no follow-up errors
    const auto find_in = [](const Schema& schema, const std::string& key) -> const Parameter* {
      for (const auto& p : schema) {
        if (p.name() == key) return &p;
      }
      return nullptr;
    };

    for (const auto& s : section.settings) {
      given.insert(s.key);
      if (const auto dot = s.key.find('.'); dot != std::string::npos) {
        const std::string prefix = s.key.substr(0, dot);
        if (prefix == "in" || prefix == "out" || prefix == "wait") {
          if (!read_port_key(section, s, prefix, s.key.substr(dot + 1), *info, base)) ok = false;
          continue;
        }
      }
      if (const Parameter* p = find_in(params, s.key)) {
        if (auto v = parse(section, s, *p)) base.parameters.set(s.key, std::move(*v));
        else ok = false;
        continue;
      }
      const Parameter* b = find_in(builtins, s.key);
      if (b == nullptr && info->periodic) b = find_in(periodic, s.key);
      if (b == nullptr) {
        std::vector<const Schema*> schemas{&params, &builtins};
        if (info->periodic) schemas.push_back(&periodic);
        std::string extra;
        if (!info->periodic && find_in(periodic, s.key) != nullptr) {
          extra = fmt::format("; '{}' is free-running, only periodic components have a rate", type);
        }
        unknown_key(section, s, schemas, extra);
        ok = false;
        continue;
      }
      const auto v = parse(section, s, *b);
      if (!v) {
        invalid.insert(s.key);
        ok = false;
        continue;
      }
      if (s.key == "enabled") {
        enabled = std::get<bool>(*v);
        if (!enabled) disabled_lines_.push_back(where(s));
      }
      if (s.key == "replicas") replicas = std::get<std::int64_t>(*v);
      if (s.key == "cpu") {
        for (auto c : std::get<IntegerList>(*v)) {
          if (c >= cpu_count()) {
            error(fmt::format("{}: [{}] cpu: CPU {} does not exist on this machine (CPUs 0-{})", where(s),
                              section.name, c, cpu_count() - 1));
            ok = false;
          }
          base.thread.cpus.push_back(static_cast<int>(c));
        }
      }
      if (s.key == "sched") {
        sched = std::get<std::string>(*v);
        sched_setting = &s;
      }
      if (s.key == "priority") {
        base.thread.priority = static_cast<int>(std::get<std::int64_t>(*v));
        priority_setting = &s;
      }
      if (s.key == "mlock") base.thread.mlock = std::get<bool>(*v);
      if (s.key == "process") {
        process = std::string(detail::trim(std::get<std::string>(*v)));
        process_setting = &s;
      }
      if (s.key == "process_per_replica") {
        per_replica = std::get<bool>(*v);
        per_replica_setting = &s;
      }
      if (s.key == "host") {
        const std::string name(detail::trim(std::get<std::string>(*v)));
        if (!name.empty() && config.host_config(name) == nullptr) {
          std::vector<std::string> names;
          for (const auto& h : config.hosts) names.push_back(h.name);
          error(fmt::format("{}: [{}] host = {}: no [host:{}] section{}{}", where(s), section.name, name, name,
                            detail::did_you_mean(name, names),
                            names.empty() ? fmt::format("; declare it with its address: [host:{}] address = IP", name)
                                          : fmt::format("; the hosts: {}", detail::join(names, ", "))));
          ok = false;
        } else if (!name.empty()) {
          host = name;
        }
      }
      if (s.key == "restart" || s.key == "restart_backoff" || s.key == "max_restarts") {
        restart_settings.emplace_back(&s, *v);
      }
      if (s.key == "log_level") base.log_level = std::get<std::string>(*v);
      if (s.key == "on_failure") {
        base.on_failure = std::get<std::string>(*v) == "continue" ? FailurePolicy::continue_ : FailurePolicy::stop;
      }
      if (s.key == "rate_hz" || s.key == "period") {
        if (period) {
          error(fmt::format("{}: [{}] set either rate_hz or period, not both", where(s), section.name));
          ok = false;
        }
        period = s.key == "period" ? std::get<Duration>(*v)
                                   : Duration(static_cast<std::int64_t>(1e9 / std::get<double>(*v)));
      }
    }

    for (const auto& p : params) {
      if (given.count(p.name()) != 0) continue;
      if (p.is_required()) {
        error(fmt::format("{}: [{}] required key '{}' is missing ({}: {})", where(section), section.name, p.name(),
                          p.constraint_summary(), p.description()));
        ok = false;
      } else {
        base.parameters.set(p.name(), p.default_value());
      }
    }
    base.thread.policy = sched == "fifo" ? SchedPolicy::fifo : sched == "rr" ? SchedPolicy::rr : SchedPolicy::other;
    if (base.thread.policy != SchedPolicy::other && base.thread.priority == 0 && invalid.count("priority") == 0) {
      error(fmt::format("{}: [{}] sched = {} needs a priority between 1 and 99", where(*sched_setting),
                        section.name, sched));
      ok = false;
    }
    if (base.thread.policy == SchedPolicy::other && base.thread.priority != 0) {
      error(fmt::format("{}: [{}] priority needs sched = fifo or rr (sched = other has no priority)",
                        where(*priority_setting), section.name));
      ok = false;
    }
    if (info->periodic) {
      if (!period && info->default_rate_hz > 0) {
        period = Duration(static_cast<std::int64_t>(1e9 / info->default_rate_hz));
      }
      if (!period && (invalid.count("rate_hz") != 0 || invalid.count("period") != 0)) {
        ok = false;  // the bad rate_hz or period is reported already
      } else if (!period) {
        error(fmt::format("{}: [{}] periodic component '{}' needs rate_hz or period", where(section),
                          section.name, type));
        ok = false;
      } else if (period->count() <= 0) {
        error(fmt::format("{}: [{}] the period must be longer than 0", where(section), section.name));
        ok = false;
      } else {
        base.period = *period;
      }
    }
    for (const auto& port : *info->ports) {
      if (base.wiring.count(port.name) != 0) continue;
      if (is_output(port.kind)) {
        base.wiring[port.name] = instance + "/" + port.name;
      } else {
        error(fmt::format("{}: [{}] input '{}' ({} of {}) is not connected: add in.{} = TOPIC", where(section),
                          section.name, port.name, to_string(port.kind), port.type, port.name));
        ok = false;
      }
    }
    // Placement: the process group of every replica ("" = the main process).
    const auto count = static_cast<std::size_t>(replicas);
    if (!process.empty() && !is_instance_name(process)) {
      error(fmt::format("{}: [{}] process: '{}' must be letters, digits, '_' or '-'", where(*process_setting),
                        section.name, process));
      ok = false;
    }
    if (process.empty() && per_replica) {
      error(fmt::format("{}: [{}] process_per_replica needs process = NAME", where(*per_replica_setting),
                        section.name));
      ok = false;
    }
    if (process.empty()) {
      for (const auto& [setting, value] : restart_settings) {
        error(fmt::format("{}: [{}] {} needs process = NAME: an instance of the main process is a thread, "
                          "restarted never (see on_failure)",
                          where(*setting), section.name, setting->key));
        ok = false;
      }
    }
    std::vector<Placement> placed;
    for (std::size_t i = 0; i < count; ++i) {
      const std::string name = count > 1 ? fmt::format("{}#{}", instance, i) : instance;
      std::string group = process;
      if (!process.empty() && per_replica && count > 1) group = fmt::format("{}#{}", process, i);
      placed.push_back({name, group, host});
    }
    for (const auto& port : *info->ports) {
      const auto wired = base.wiring.find(port.name);
      if (wired == base.wiring.end()) continue;
      auto& uses = enabled ? topic_uses_[wired->second] : disabled_topic_uses_[wired->second];
      uses.push_back({section.name, port.name, port.kind, port.type, where_wired(section, port.name), placed});
    }
    if (!process.empty() && enabled && ok) {
      auto& group = groups_[process];
      group.used = true;
      if (group.hosts.emplace(host, section.name).second && group.hosts.size() > 1) {
        const auto& first = *group.hosts.begin();
        const auto& other = *std::next(group.hosts.begin());
        error(fmt::format("{}: [{}] process = {}: process '{}' has instances on host '{}' ([{}]) and on host '{}' "
                          "([{}]); a process runs on one host: give them different process names",
                          where(*process_setting), section.name, process, process, first.first, first.second,
                          other.first, other.second));
        ok = false;
      }
      for (const auto& [setting, value] : restart_settings) {
        set_group_key(group, setting->key, value, where(*setting), section.name);
      }
    }
    if (!ok || !enabled) return;
    for (std::size_t i = 0; i < count; ++i) {
      InstanceConfig instance_config = base;
      instance_config.replica = i;
      instance_config.replicas = count;
      instance_config.name = placed[i].instance;
      instance_config.process = placed[i].process;
      instance_config.host = placed[i].host;
      if (!instance_config.process.empty()) group_base_[instance_config.process] = process;
      config.instances.push_back(std::move(instance_config));
    }
  }

  // The process groups, in order of first use, with their restart settings.
  void build_processes(SystemConfig& config) {
    for (const auto& instance : config.instances) {
      if (instance.process.empty()) continue;
      auto it = std::find_if(config.processes.begin(), config.processes.end(),
                             [&](const ProcessConfig& p) { return p.name == instance.process; });
      if (it == config.processes.end()) {
        ProcessConfig group;
        group.name = instance.process;
        group.origin = instance.origin;
        group.host = instance.host;
        const auto& keys = groups_[group_base_[instance.process]].keys;
        if (const auto k = keys.find("restart"); k != keys.end()) {
          const auto& text = std::get<std::string>(k->second.value);
          group.restart = text == "always"       ? RestartPolicy::always
                          : text == "on-failure" ? RestartPolicy::on_failure
                                                 : RestartPolicy::never;
        }
        if (const auto k = keys.find("restart_backoff"); k != keys.end()) {
          group.restart_backoff = std::get<Duration>(k->second.value);
        }
        if (const auto k = keys.find("max_restarts"); k != keys.end()) {
          group.max_restarts = std::get<std::int64_t>(k->second.value);
        }
        config.processes.push_back(std::move(group));
        it = config.processes.end() - 1;
      }
      it->instances.push_back(instance.name);
    }
    std::vector<std::string> used;
    for (const auto& [name, group] : groups_) {
      if (group.used) used.push_back(name);
    }
    for (const auto& [name, group] : groups_) {
      if (group.used || group.section_line == 0) continue;
      error(fmt::format("{}:{}: [process:{}] no instance has process = {}{}", file_, group.section_line, name, name,
                        detail::did_you_mean(name, used)));
    }
  }

  SystemConfig build(std::vector<Section> sections, const ConfigOptions& options) {
    SystemConfig config;
    config.file = file_;
    {
      auto stem = std::filesystem::path(file_).stem().string();
      if (!stem.empty()) config.name = stem;
    }
    apply_overrides(sections, options.overrides);
    // [system] first: its log level and failure policy are the instances' defaults.
    for (const auto& section : sections) {
      if (section.name == "system") read_system(section, config);
    }
    for (const auto& section : sections) {
      if (section.name.rfind("host:", 0) == 0) read_host(section, config);
    }
    check_hosts(config, options.host);
    for (const auto& section : sections) {
      if (section.name == "system") continue;
      if (section.name == "dds") {
        read_dds(section, config);
        continue;
      }
      if (section.name.rfind("topic:", 0) == 0) {
        read_topic(section);
        continue;
      }
      if (section.name.rfind("process:", 0) == 0) {
        read_process_section(section);
        continue;
      }
      if (section.name.rfind("host:", 0) == 0) continue;  // read first
      const auto colon = section.name.find(':');
      if (colon == std::string::npos || colon == 0) {
        error(
            fmt::format("{}: unknown section [{}]: expected [system], [dds], [topic:NAME], [process:NAME], "
                        "[host:NAME] or [component:instance]{}",
                        where(section), section.name, detail::did_you_mean(section.name, {"system", "dds"})));
        continue;
      }
      if (section.name.rfind("topic:", 0) != 0) read_instance(section, config);
    }
    build_processes(config);
    check_topics(config);
    resolve_dds(config);
    if (errors_.empty()) check_something_runs(config);
    if (!errors_.empty()) throw Error(detail::join(errors_, "\n"));
    return config;
  }

  // What `compage run` refuses is refused here too, so that `validate` says it first: a
  // system without an enabled instance, and a host on which no enabled instance runs.
  void check_something_runs(const SystemConfig& config) {
    if (config.instances.empty()) {
      if (instance_lines_.empty()) {
        error(
            fmt::format("{}: no instance to run: the file has no [component:instance] section "
                        "(`compage list` shows the components, `compage config NAME` prints one)",
                        file_));
      } else {
        error(fmt::format("{}: no enabled instance to run: every instance has enabled = false ({})", file_,
                          detail::join(disabled_lines_, ", ")));
      }
      return;
    }
    for (const auto& host : config.hosts) {
      const bool used = std::any_of(config.instances.begin(), config.instances.end(),
                                    [&](const InstanceConfig& i) { return i.host == host.name; });
      if (!used) {
        error(
            fmt::format("{}: [host:{}] no enabled instance runs on this host (`compage run --host {}` would "
                        "have nothing to start); place one with host = {} or remove the section",
                        host.origin.describe(), host.name, host.name, host.name));
      }
    }
  }

 private:
  std::string file_;
  const ComponentRegistry& registry_;
  std::vector<std::string> errors_;
  std::map<std::string, int> instance_lines_;
  std::map<std::string, std::string> host_address_lines_;
  std::set<std::string> host_address_refused_;  // hosts whose address was refused (reported)
  std::vector<std::string> disabled_lines_;     // "file:line" of each enabled = false
  std::string system_failure_ = "stop";

  std::map<std::string, Group> groups_;            // by `process =` value
  std::map<std::string, std::string> group_base_;  // group name ("w#1") -> `process =` value ("w")
  struct TopicSection {
    TopicConfig config;
    int line = 0;
    int transport_line = 0;
    int policy_line = 0;  // 0: not set in the section
  };
  std::map<std::string, std::vector<TopicUse>> topic_uses_;
  std::map<std::string, std::vector<TopicUse>> disabled_topic_uses_;
  std::map<std::string, TopicSection> topic_sections_;
  std::map<std::string, std::string> wired_lines_;
};

std::vector<Section> to_sections(const detail::IniDocument& document) {
  std::vector<Section> out;
  for (const auto& s : document.sections) {
    Section section{s.name, s.line, {}};
    for (const auto& e : s.entries) section.settings.push_back({e.key, e.value, e.line, {}});
    out.push_back(std::move(section));
  }
  return out;
}

const Schema& restart_parameters() {
  static const Schema schema{
      Parameter::string("restart", "never",
                        "when the process group's process ends: restart it never, on-failure (exit code not 0, "
                        "or a signal) or always; needs process = NAME")
          .choices({"never", "on-failure", "always"}),
      Parameter::duration("restart_backoff", 500ms, "delay before the first restart; doubles with each, at most 30s")
          .range(0, 3600),
      Parameter::integer("max_restarts", 10, "restarts before the process group stays down; 0 = no limit")
          .range(0, 1000000),
  };
  return schema;
}

}  // namespace

const Schema& builtin_instance_schema() {
  static const Schema schema = [] {
    return Schema{
        Parameter::boolean("enabled", true, "false skips this section (still validated)"),
        Parameter::integer("replicas", 1, "number of instances, named NAME#0 .. NAME#N-1 when above 1").range(1, 1024),
        Parameter::integers("cpu", {}, "CPU affinity of the instance's thread (CPUs of this machine); empty = any CPU")
            .range(0, 1023),
        Parameter::string("sched", "other", "scheduling policy of the thread").choices({"other", "fifo", "rr"}),
        Parameter::integer("priority", 0, "real-time priority for sched = fifo/rr").range(0, 99),
        Parameter::boolean("mlock", false, "lock the process's memory (mlockall) and prefault this thread's stack"),
        Parameter::string("log_level", "info", "log level of this instance (default: the system's)").choices(log_levels),
        Parameter::string("on_failure", "stop", "when this instance fails: stop the system or continue without it")
            .choices({"stop", "continue"}),
        Parameter::string("process", "",
                          "process group to run in: a child process that compage run starts and supervises; "
                          "empty = a thread of the main process"),
        Parameter::boolean("process_per_replica", false,
                           "with replicas above 1 and process = NAME: one process per replica, NAME#0 .. NAME#N-1"),
        Parameter::string("host", "",
                          "host to run on: a [host:NAME] section; empty = the first one (or this machine in a "
                          "system without hosts)"),
        restart_parameters()[0],
        restart_parameters()[1],
        restart_parameters()[2],
    };
  }();
  return schema;
}

const Schema& process_schema() { return restart_parameters(); }

const Schema& host_schema() {
  static const Schema schema{
      Parameter::string(
          "address", "",
          "IPv4 address the other hosts reach this one at (a DDS static peer; not a host name); "
          "required with two or more hosts"),
      Parameter::strings(
          "interfaces", {},
          "network interfaces (names or addresses) DDS uses on this host; empty = the one with "
          "address"),
  };
  return schema;
}

const HostConfig* SystemConfig::host_config(std::string_view host_name) const {
  for (const auto& h : hosts) {
    if (h.name == host_name) return &h;
  }
  return nullptr;
}

bool TopicConfig::used_on(std::string_view host_name) const {
  return host_transports.empty() || host_transports.find(host_name) != host_transports.end();
}

SystemConfig part_on_host(const SystemConfig& config) {
  SystemConfig part = config;
  if (config.hosts.empty()) return part;
  std::erase_if(part.instances, [&](const InstanceConfig& i) { return i.host != config.host; });
  std::erase_if(part.processes, [&](const ProcessConfig& p) { return p.host != config.host; });
  return part;
}

const Schema& periodic_schema() {
  static const Schema schema{
      Parameter::real("rate_hz", 0, "loop rate in Hz (or set period)").range(1e-6, 1e6),
      Parameter::duration("period", Duration{0}, "loop period (or set rate_hz)").range(1e-9, 1e6),
  };
  return schema;
}

const Schema& topic_schema() {
  static const Schema schema{
      Parameter::boolean("external", false,
                         "endpoints outside this .ini file (another compage process or icom program) use this topic"),
  };
  return schema;
}

const ProcessConfig* SystemConfig::process(std::string_view process_name) const {
  for (const auto& p : processes) {
    if (p.name == process_name) return &p;
  }
  return nullptr;
}

const char* to_string(RestartPolicy policy) noexcept {
  switch (policy) {
    case RestartPolicy::never: return "never";
    case RestartPolicy::on_failure: return "on-failure";
    case RestartPolicy::always: return "always";
  }
  return "?";
}

const TopicConfig* SystemConfig::topic(std::string_view topic_name) const {
  for (const auto& t : topics) {
    if (t.name == topic_name) return &t;
  }
  return nullptr;
}

const char* to_string(PortKind kind) noexcept {
  switch (kind) {
    case PortKind::publisher: return "publisher";
    case PortKind::subscriber: return "subscriber";
    case PortKind::pusher: return "pusher";
    case PortKind::puller: return "puller";
    case PortKind::requester: return "requester";
    case PortKind::replier: return "replier";
  }
  return "?";
}

bool is_output(PortKind kind) noexcept {
  return kind == PortKind::publisher || kind == PortKind::pusher || kind == PortKind::requester;
}

const Schema& system_schema() {
  static const Schema schema{
      Parameter::string("name", "", "name of the system (default: the file's name)"),
      Parameter::string("log_level", "info", "default log level of every instance").choices(log_levels),
      Parameter::duration("stop_timeout", 5s, "time every instance together gets to stop").range(0, 3600),
      Parameter::duration("duration", Duration{0}, "stop after this long; 0 = until a signal or all done")
          .min(0),
      Parameter::boolean("strict_realtime", false,
                         "cpu/sched/mlock settings that cannot be applied are errors, not warnings"),
      Parameter::boolean("print_statistics", true, "print each instance's loop statistics at shutdown"),
      Parameter::string("on_failure", "stop", "default of every instance's on_failure")
          .choices({"stop", "continue"}),
      Parameter::boolean("join", false,
                         "this run joins a run of the same system already on this host (otherwise refused)"),
  };
  return schema;
}

SystemConfig parse_system_config(std::string_view text, const std::string& name, const ComponentRegistry& registry,
                                 const ConfigOptions& options) {
  const auto document = detail::parse_ini(text, name);
  return Validator(name, registry).build(to_sections(document), options);
}

SystemConfig load_system_config(const std::filesystem::path& file, const ComponentRegistry& registry,
                                const ConfigOptions& options) {
  const auto document = detail::read_ini_file(file);
  return Validator(file.string(), registry).build(to_sections(document), options);
}

std::string markdown_table(const Schema& schema) {
  std::string out = "| key | type | default | description |\n|---|---|---|---|\n";
  for (const auto& p : schema) {
    const std::string value = format_value(p.default_value());
    out += fmt::format("| `{}` | {} | {} | {} |\n", p.name(), p.constraint_summary(),
                       value.empty() ? std::string("(empty)") : "`" + value + "`", p.description());
  }
  return out;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  return detail::did_you_mean(word, candidates);
}

namespace {
// Comment lines of a default section, wrapped so that every line stays well below the
// longest line the .ini reader accepts: the section must read back as printed.
std::string comment(std::string_view text) {
  constexpr std::size_t width = 100;
  std::string out;
  std::string line = ";";
  const auto flush = [&] {
    out += line + "\n";
    line = ";";
  };
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find(' ', begin);
    if (end == std::string_view::npos) end = text.size();
    std::string_view word = text.substr(begin, end - begin);
    begin = end + 1;
    if (word.empty()) continue;
    if (line.size() > 1 && line.size() + 1 + word.size() > width) flush();
    while (word.size() + 2 > width) {  // a single word longer than a line: split it
      if (line.size() > 1) flush();
      line += " " + std::string(word.substr(0, width - 2));
      word.remove_prefix(width - 2);
      flush();
    }
    if (!word.empty()) line += " " + std::string(word);
  }
  if (line.size() > 1 || out.empty()) flush();
  return out;
}
}  // namespace

std::string default_section(const ComponentInfo& component, const std::string& instance) {
  std::string out;
  out += comment(fmt::format("{} - {}", component.name, component.summary));
  if (!component.plugin.empty()) out += comment(fmt::format("plugin: {}", component.plugin.string()));
  out += fmt::format("; {} component\n", component.periodic ? "periodic" : "free-running");
  std::string instance_name = instance.empty() ? component.name : instance;
  // The default instance name is shortened where `[component:instance]` would be longer than
  // the longest section name the reader accepts: the section must read back as printed.
  if (instance.empty() && component.name.size() * 2 + 1 > detail::max_ini_name &&
      component.name.size() + 2 <= detail::max_ini_name) {
    instance_name.resize(detail::max_ini_name - component.name.size() - 1);
  }
  out += fmt::format("[{}:{}]\n", component.name, instance_name);
  const auto describe = [&out](const Parameter& p, bool commented) {
    out += comment(fmt::format("{} ({})", p.description(), p.constraint_summary()));
    const std::string value = format_value(p.default_value());
    out += fmt::format("{}{} ={}{}\n", commented ? ";" : "", p.name(), value.empty() ? "" : " ", value);
  };
  if (component.periodic) {
    if (component.default_rate_hz > 0) {
      out += fmt::format("; loop rate in Hz (or set period); default {}\n", component.default_rate_hz);
      out += fmt::format("rate_hz = {}\n", format_value(component.default_rate_hz));
    } else {
      out += "; loop rate in Hz (or set period = 10ms); required\n";
      out += "rate_hz = 10\n";
    }
  }
  if (!component.ports->empty()) out += "\n; ports (outputs default to the topic INSTANCE/PORT; inputs must be wired)\n";
  for (const auto& port : *component.ports) {
    out += comment(fmt::format("{} of {}{}{}", to_string(port.kind), port.type, port.description.empty() ? "" : ": ",
                               port.description));
    if (is_output(port.kind)) {
      out += fmt::format("out.{} = {}/{}\n", port.name, instance.empty() ? component.name : instance, port.name);
    } else {
      out += fmt::format(";in.{} = TOPIC\n", port.name);
    }
  }
  if (!component.schema->empty()) out += "\n; parameters\n";
  for (const auto& p : *component.schema) describe(p, false);
  out += "\n; built-in keys of every instance (defaults shown)\n";
  for (const auto& p : builtin_instance_schema()) describe(p, true);
  return out;
}

}  // namespace compage
