// [component:instance] sections: the component's parameters, the built-in keys
// (builtin_keys.cpp), ports, and the checks once the section is read.

#include <fmt/format.h>

#include <icom/error.hpp>

#include "builtin_keys.hpp"
#include "text.hpp"

namespace compage::config {
namespace {

const Parameter* find_parameter(const Schema& schema, const std::string& key) {
  for (const auto& p : schema) {
    if (p.name() == key) return &p;
  }
  return nullptr;
}

// Where each replica runs: its name, its process group ("" = the main process), its host.
std::vector<Placement> placements(const InstanceDraft& d) {
  const auto count = static_cast<std::size_t>(d.replicas);
  std::vector<Placement> placed;
  for (std::size_t i = 0; i < count; ++i) {
    const std::string name = count > 1 ? fmt::format("{}#{}", d.base.section, i) : d.base.section;
    std::string group = d.process;
    if (!d.process.empty() && d.per_replica && count > 1) group = fmt::format("{}#{}", d.process, i);
    placed.push_back({name, group, d.host});
  }
  return placed;
}

}  // namespace

void Validator::read_instance(const Section& section, SystemConfig& config) {
  const auto colon = section.name.find(':');
  const std::string type = section.name.substr(0, colon);
  const std::string instance = section.name.substr(colon + 1);
  const bool named = check_instance_name(section, instance);
  const ComponentInfo* info = find_component(section, type);
  if (info == nullptr) return;  // its keys cannot be checked without a schema

  InstanceDraft draft(*this, section, config);
  draft.ok = named;
  draft.base.section = instance;
  draft.base.component = type;
  draft.base.info = info;
  draft.base.origin = {file_, section.line};
  draft.base.log_level = config.log_level;
  draft.base.on_failure = system_failure_ == "continue" ? FailurePolicy::continue_ : FailurePolicy::stop;
  draft.host = config.hosts.empty() ? std::string() : config.hosts.front().name;

  std::set<std::string> given;
  for (const auto& s : section.settings) {
    given.insert(s.key);
    if (!read_instance_key(section, s, draft)) draft.ok = false;
  }
  if (!check_parameters(section, given, draft)) draft.ok = false;
  if (!check_thread(section, draft)) draft.ok = false;
  if (!check_period(section, draft)) draft.ok = false;
  if (!check_ports(section, draft)) draft.ok = false;
  if (!check_placement(section, draft)) draft.ok = false;
  const std::vector<Placement> placed = placements(draft);
  use_topics(section, draft, placed);
  if (!draft.process.empty() && draft.enabled && draft.ok && !join_group(section, draft)) draft.ok = false;
  if (draft.ok && draft.enabled) add_instances(draft, placed, config);
}

bool Validator::check_instance_name(const Section& section, const std::string& instance) {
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
  return ok;
}

// The component of a section; nullptr (reported, with where plugins were looked for) when
// no plugin provides it.
const ComponentInfo* Validator::find_component(const Section& section, const std::string& type) {
  const ComponentInfo* info = registry_.find(type);
  if (info != nullptr) return info;
  auto candidates = registry_.names();
  for (const char* kind : {"topic", "process", "host"}) candidates.emplace_back(kind);
  std::string message = fmt::format("{}: [{}] unknown component '{}'{}", where(section), section.name, type,
                                    detail::did_you_mean(type, candidates));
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
  return nullptr;
}

// One key of an instance section: a port key, a parameter of the component, or a built-in
// key. False when refused (reported).
bool Validator::read_instance_key(const Section& section, const Setting& s, InstanceDraft& draft) {
  const ComponentInfo& info = *draft.base.info;
  if (const auto dot = s.key.find('.'); dot != std::string::npos) {
    const std::string prefix = s.key.substr(0, dot);
    if (prefix == "in" || prefix == "out" || prefix == "wait") {
      return read_port_key(section, s, prefix, s.key.substr(dot + 1), info, draft.base);
    }
  }
  if (const Parameter* p = find_parameter(*info.schema, s.key)) {
    auto v = parse(section, s, *p);
    if (v) draft.base.parameters.set(s.key, std::move(*v));
    return v.has_value();
  }
  const InstanceKey* key = find_key(instance_keys(), s.key);
  if (key == nullptr && info.periodic) key = find_key(periodic_keys(), s.key);
  if (key == nullptr) {
    std::vector<const Schema*> schemas{info.schema, &builtin_instance_schema()};
    if (info.periodic) schemas.push_back(&periodic_schema());
    std::string extra;
    if (!info.periodic && find_key(periodic_keys(), s.key) != nullptr) {
      extra =
          fmt::format("; '{}' is free-running, only periodic components have a rate", draft.base.component);
    }
    unknown_key(section, s, schemas, extra);
    return false;
  }
  const auto v = parse(section, s, key->parameter);
  if (!v) {
    draft.invalid.insert(s.key);
    return false;
  }
  return key->bind(draft, s, *v);
}

// Every parameter of the component not given: its default, or an error when it is required.
bool Validator::check_parameters(const Section& section, const std::set<std::string>& given,
                                 InstanceDraft& draft) {
  bool ok = true;
  for (const auto& p : *draft.base.info->schema) {
    if (given.count(p.name()) != 0) continue;
    if (p.is_required()) {
      error(fmt::format("{}: [{}] required key '{}' is missing ({}: {})", where(section), section.name,
                        p.name(), p.constraint_summary(), p.description()));
      ok = false;
    } else {
      draft.base.parameters.set(p.name(), p.default_value());
    }
  }
  return ok;
}

// sched and priority go together: fifo/rr need a priority, other has none.
bool Validator::check_thread(const Section& section, InstanceDraft& draft) {
  auto& thread = draft.base.thread;
  thread.policy = draft.sched == "fifo" ? SchedPolicy::fifo
                  : draft.sched == "rr" ? SchedPolicy::rr
                                        : SchedPolicy::other;
  if (thread.policy != SchedPolicy::other && thread.priority == 0 && draft.invalid.count("priority") == 0) {
    error(fmt::format("{}: [{}] sched = {} needs a priority between 1 and 99", where(*draft.sched_setting),
                      section.name, draft.sched));
    return false;
  }
  if (thread.policy == SchedPolicy::other && thread.priority != 0) {
    error(fmt::format("{}: [{}] priority needs sched = fifo or rr (sched = other has no priority)",
                      where(*draft.priority_setting), section.name));
    return false;
  }
  return true;
}

// A periodic component's period: rate_hz, period or the component's default rate.
bool Validator::check_period(const Section& section, InstanceDraft& draft) {
  const ComponentInfo& info = *draft.base.info;
  if (!info.periodic) return true;
  auto& period = draft.period;
  if (!period && info.default_rate_hz > 0)
    period = Duration(static_cast<std::int64_t>(1e9 / info.default_rate_hz));
  if (!period && (draft.invalid.count("rate_hz") != 0 || draft.invalid.count("period") != 0)) {
    return false;  // the bad rate_hz or period is reported already
  }
  if (!period) {
    error(fmt::format("{}: [{}] periodic component '{}' needs rate_hz or period", where(section),
                      section.name, draft.base.component));
    return false;
  }
  if (period->count() <= 0) {
    error(fmt::format("{}: [{}] the period must be longer than 0", where(section), section.name));
    return false;
  }
  draft.base.period = *period;
  return true;
}

// Outputs left unwired get their default topic INSTANCE/PORT; every input must be wired.
bool Validator::check_ports(const Section& section, InstanceDraft& draft) {
  bool ok = true;
  for (const auto& port : *draft.base.info->ports) {
    if (draft.base.wiring.count(port.name) != 0) continue;
    if (is_output(port.kind)) {
      draft.base.wiring[port.name] = draft.base.section + "/" + port.name;
    } else {
      error(fmt::format("{}: [{}] input '{}' ({} of {}) is not connected: add in.{} = TOPIC", where(section),
                        section.name, port.name, to_string(port.kind), port.type, port.name));
      ok = false;
    }
  }
  return ok;
}

// process, process_per_replica and the restart keys: what needs a process group has one.
bool Validator::check_placement(const Section& section, InstanceDraft& draft) {
  bool ok = true;
  if (!draft.process.empty() && !is_instance_name(draft.process)) {
    error(fmt::format("{}: [{}] process: '{}' must be letters, digits, '_' or '-'",
                      where(*draft.process_setting), section.name, draft.process));
    ok = false;
  }
  if (draft.process.empty() && draft.per_replica) {
    error(fmt::format("{}: [{}] process_per_replica needs process = NAME", where(*draft.per_replica_setting),
                      section.name));
    ok = false;
  }
  if (draft.process.empty()) {
    for (const auto& [setting, value] : draft.restart_settings) {
      error(
          fmt::format("{}: [{}] {} needs process = NAME: an instance of the main process is a thread, "
                      "restarted never (see on_failure)",
                      where(*setting), section.name, setting->key));
      ok = false;
    }
  }
  return ok;
}

// Each wired port of every replica, for the checks of its topic (disabled ones apart).
void Validator::use_topics(const Section& section, const InstanceDraft& draft,
                           const std::vector<Placement>& placed) {
  for (const auto& port : *draft.base.info->ports) {
    const auto wired = draft.base.wiring.find(port.name);
    if (wired == draft.base.wiring.end()) continue;
    auto& uses = draft.enabled ? topic_uses_[wired->second] : disabled_topic_uses_[wired->second];
    uses.push_back({section.name, port.name, port.kind, port.type, where_wired(section, port.name), placed});
  }
}

void Validator::add_instances(const InstanceDraft& draft, const std::vector<Placement>& placed,
                              SystemConfig& config) {
  for (std::size_t i = 0; i < placed.size(); ++i) {
    InstanceConfig instance = draft.base;
    instance.replica = i;
    instance.replicas = placed.size();
    instance.name = placed[i].instance;
    instance.process = placed[i].process;
    instance.host = placed[i].host;
    if (!instance.process.empty()) group_base_[instance.process] = draft.process;
    config.instances.push_back(std::move(instance));
  }
}

// `in.PORT`, `out.PORT` (the topic) and `wait.PORT` (the endpoint's wait strategy).
bool Validator::read_port_key(const Section& section, const Setting& s, const std::string& prefix,
                              const std::string& name, const ComponentInfo& info, InstanceConfig& base) {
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
    error(fmt::format("{}: [{}] {}: port '{}' is {} {}; wire it with {}.{}", where(s), section.name, s.key,
                      name, is_output(port->kind) ? "an output," : "an input,", to_string(port->kind),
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

std::string Validator::where_wired(const Section& section, const std::string& port) const {
  const auto it = wired_lines_.find(section.name + "\n" + port);
  return it != wired_lines_.end() ? it->second : where(section) + " (default topic)";
}

}  // namespace compage::config
