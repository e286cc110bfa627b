#pragma once
// The built-in keys of an .ini file, each declared once: its schema entry (type, default,
// doc: what `compage reference` prints) and the binder that stores a parsed value.

#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "validator.hpp"

namespace compage::config {

// An instance section being read: its InstanceConfig and what its built-in keys decide about
// scheduling and placement, checked once the whole section is read (instance.cpp).
struct InstanceDraft {
  InstanceDraft(Validator& v, const Section& s, const SystemConfig& c)
      : validator(v), section(s), config(c) {}

  Validator& validator;
  const Section& section;
  const SystemConfig& config;
  InstanceConfig base;
  bool ok = true;  // false: an error was reported, the instance is not built
  bool enabled = true;
  std::int64_t replicas = 1;
  std::optional<Duration> period;
  const Setting* period_setting = nullptr;  // rate_hz or period, whichever came first
  std::string sched = "other";
  const Setting* sched_setting = nullptr;
  const Setting* priority_setting = nullptr;
  std::string process;
  const Setting* process_setting = nullptr;
  bool per_replica = false;
  const Setting* per_replica_setting = nullptr;
  std::vector<std::pair<const Setting*, Value>> restart_settings;
  std::string host;
  std::set<std::string> invalid;  // given but refused: already reported, no follow-up errors
};

// A built-in key of instance sections; `bind` returns false when it refused the value (reported).
struct InstanceKey {
  Parameter parameter;
  bool (*bind)(InstanceDraft& draft, const Setting& s, const Value& value);
};

// A key of the [system] section.
struct SystemKey {
  Parameter parameter;
  void (*bind)(Validator& validator, SystemConfig& config, const Value& value);
};

// A key of a [host:NAME] section; `bind` reports what it refuses.
struct HostKey {
  Parameter parameter;
  void (*bind)(Validator& validator, const Section& section, const Setting& s, const Value& value,
               HostConfig& host);
};

const std::vector<InstanceKey>& instance_keys();  // every instance section
const std::vector<InstanceKey>& periodic_keys();  // periodic instances only
const std::vector<SystemKey>& system_keys();
const std::vector<HostKey>& host_keys();

// The entry of `key` in `table`, nullptr when there is none.
template <class Key>
const Key* find_key(const std::vector<Key>& table, std::string_view key) {
  for (const auto& entry : table) {
    if (entry.parameter.name() == key) return &entry;
  }
  return nullptr;
}

// The schema entries of a table, for the public *_schema() functions.
template <class Key>
Schema schema_of(const std::vector<Key>& table) {
  Schema schema;
  for (const auto& entry : table) schema.push_back(entry.parameter);
  return schema;
}

}  // namespace compage::config
