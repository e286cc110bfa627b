// Process groups: [process:NAME] sections, the instances placed in each (`process = NAME`), and
// their restart settings, given by the section or by one of the instances.

#include <algorithm>

#include <fmt/format.h>

#include "builtin_keys.hpp"
#include "text.hpp"

namespace compage::config {

void Validator::read_process_section(const Section& section) {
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
    const auto it =
        std::find_if(schema.begin(), schema.end(), [&](const Parameter& p) { return p.name() == s.key; });
    if (it == schema.end()) {
      unknown_key(section, s, {&schema});
      continue;
    }
    if (auto v = parse(section, s, *it)) set_group_key(group, s.key, *v, where(s), section.name);
  }
}

// A restart key given for a group by its section or by one of its instances; two places
// giving different values are an error naming both.
void Validator::set_group_key(Group& group, const std::string& key, const Value& value, const std::string& at,
                              const std::string& section) {
  const auto it = group.keys.find(key);
  if (it != group.keys.end() && format_value(it->second.value) != format_value(value)) {
    error(fmt::format("{}: [{}] {} = {} conflicts with {} = {} for the same process group at {} ([{}])", at,
                      section, key, format_value(value), key, format_value(it->second.value),
                      it->second.where, it->second.section));
    return;
  }
  group.keys[key] = {value, at, section};
}

// An enabled instance with `process = NAME` joins its group: one host per group, and its
// restart settings become the group's. False when refused (reported).
bool Validator::join_group(const Section& section, const InstanceDraft& draft) {
  auto& group = groups_[draft.process];
  group.used = true;
  bool ok = true;
  if (group.hosts.emplace(draft.host, section.name).second && group.hosts.size() > 1) {
    const auto& first = *group.hosts.begin();
    const auto& other = *std::next(group.hosts.begin());
    error(
        fmt::format("{}: [{}] process = {}: process '{}' has instances on host '{}' ([{}]) and on host '{}' "
                    "([{}]); a process runs on one host: give them different process names",
                    where(*draft.process_setting), section.name, draft.process, draft.process, first.first,
                    first.second, other.first, other.second));
    ok = false;
  }
  for (const auto& [setting, value] : draft.restart_settings) {
    set_group_key(group, setting->key, value, where(*setting), section.name);
  }
  return ok;
}

namespace {

// The restart settings of a group as its keys give them (the defaults where none does).
void apply_group_keys(const std::map<std::string, GroupKey>& keys, ProcessConfig& group) {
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
}

}  // namespace

// The process groups, in order of first use, with their restart settings.
void Validator::build_processes(SystemConfig& config) {
  for (const auto& instance : config.instances) {
    if (instance.process.empty()) continue;
    auto it = std::find_if(config.processes.begin(), config.processes.end(),
                           [&](const ProcessConfig& p) { return p.name == instance.process; });
    if (it == config.processes.end()) {
      ProcessConfig group;
      group.name = instance.process;
      group.origin = instance.origin;
      group.host = instance.host;
      apply_group_keys(groups_[group_base_[instance.process]].keys, group);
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
    error(fmt::format("{}:{}: [process:{}] no instance has process = {}{}", file_, group.section_line, name,
                      name, detail::did_you_mean(name, used)));
  }
}

}  // namespace compage::config
