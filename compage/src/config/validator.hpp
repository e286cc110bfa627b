#pragma once
// The validator of an .ini file: reads every section into a SystemConfig and collects every
// problem as "file:line: [section] key: why". Its members are defined by idea:
//   validator.cpp       the order of the sections, --set overrides, the common checks
//   system_section.cpp  [system] and [dds]
//   hosts.cpp           [host:NAME] and the DDS settings of the selected host
//   process_groups.cpp  [process:NAME] and the process groups of the instances
//   instance.cpp        [component:instance] sections (builtin_keys.cpp: their built-in keys)
//   topics.cpp          [topic:NAME], the checks of every topic, transport resolution

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "compage/config.hpp"

namespace compage::config {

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

// A restart key of a process group and where it was given.
struct GroupKey {
  Value value;
  std::string where;
  std::string section;
};
// A process group: its [process:NAME] section, its keys, the hosts of its instances.
struct Group {
  int section_line = 0;  // its [process:NAME] section, 0: none
  bool used = false;
  std::map<std::string, GroupKey> keys;      // restart, restart_backoff, max_restarts
  std::map<std::string, std::string> hosts;  // host -> the first section placing it there
};
// A [topic:NAME] section as read.
struct TopicSection {
  TopicConfig config;
  int line = 0;
  int transport_line = 0;
  int policy_line = 0;  // 0: not set in the section
};
// One replica's endpoint of a topic.
struct TopicEnd {
  const TopicUse* use;
  const Placement* at;
};

// Every endpoint of a topic, its hosts, and where its transport was set (for errors).
struct TopicEnds {
  std::vector<TopicEnd> all;
  std::set<std::string> hosts;
  std::set<std::string> writer_hosts;
  std::string at_transport;
};

struct InstanceDraft;

bool is_instance_name(std::string_view name);
bool is_topic_name(std::string_view name);

class Validator {
 public:
  Validator(std::string file, const ComponentRegistry& registry)
      : file_(std::move(file)), registry_(registry) {}

  SystemConfig build(std::vector<Section> sections, const ConfigOptions& options);

  std::string where(const Setting& s) const;
  std::string where(const Section& s) const;
  const std::string& file() const { return file_; }
  void error(std::string message) { errors_.push_back(std::move(message)); }
  // Parses a key against a schema; reports and returns nullopt on failure.
  std::optional<Value> parse(const Section& section, const Setting& s, const Parameter& p);
  void unknown_key(const Section& section, const Setting& s, const std::vector<const Schema*>& schemas,
                   const std::string& extra = "");
  // What a built-in key of an instance records for the checks after its section.
  void note_disabled(const Setting& s) { disabled_lines_.push_back(where(s)); }
  const std::string& system_failure() const { return system_failure_; }
  void set_system_failure(std::string policy) { system_failure_ = std::move(policy); }
  void note_host_address(const std::string& host, std::string at) {
    host_address_lines_[host] = std::move(at);
  }
  void refuse_host_address(const std::string& host) { host_address_refused_.insert(host); }

 private:
  void apply_overrides(std::vector<Section>& sections, const std::vector<std::string>& overrides);
  void read_sections(const std::vector<Section>& sections, SystemConfig& config);
  void check_something_runs(const SystemConfig& config);

  // system_section.cpp
  void read_system(const Section& section, SystemConfig& config);
  void read_dds(const Section& section, SystemConfig& config);

  // hosts.cpp
  void read_host(const Section& section, SystemConfig& config);
  void check_host_addresses(const SystemConfig& config);
  void check_hosts(SystemConfig& config, const std::string& selected);
  void resolve_dds(SystemConfig& config);

  // process_groups.cpp
  void read_process_section(const Section& section);
  void set_group_key(Group& group, const std::string& key, const Value& value, const std::string& at,
                     const std::string& section);
  bool join_group(const Section& section, const InstanceDraft& draft);
  void build_processes(SystemConfig& config);

  // instance.cpp
  void read_instance(const Section& section, SystemConfig& config);
  const ComponentInfo* find_component(const Section& section, const std::string& type);
  bool check_instance_name(const Section& section, const std::string& instance);
  bool read_instance_key(const Section& section, const Setting& s, InstanceDraft& draft);
  bool check_thread(const Section& section, InstanceDraft& draft);
  bool check_period(const Section& section, InstanceDraft& draft);
  bool check_parameters(const Section& section, const std::set<std::string>& given, InstanceDraft& draft);
  bool check_ports(const Section& section, InstanceDraft& draft);
  bool check_placement(const Section& section, InstanceDraft& draft);
  void use_topics(const Section& section, const InstanceDraft& draft, const std::vector<Placement>& placed);
  void add_instances(const InstanceDraft& draft, const std::vector<Placement>& placed, SystemConfig& config);
  bool read_port_key(const Section& section, const Setting& s, const std::string& prefix,
                     const std::string& name, const ComponentInfo& info, InstanceConfig& base);
  std::string where_wired(const Section& section, const std::string& port) const;

  // topics.cpp
  void read_topic(const Section& section);
  void read_topic_key(const Section& section, const Setting& s, TopicSection& topic);
  void check_topic_uses(const std::string& name, const std::vector<TopicUse>& uses, const TopicConfig& topic,
                        const std::string& section_text);
  void check_topic_policy(const std::string& name, TopicConfig& topic);
  void check_topics(SystemConfig& config);
  void check_unused_topic_sections();
  void resolve_transport(TopicConfig& topic, const std::vector<TopicUse>& uses,
                         const std::string& section_text, const SystemConfig& config);
  void resolve_across_hosts(TopicConfig& topic, const std::vector<TopicUse>& uses, const TopicEnds& ends);
  icom::Transport local_transport(const TopicConfig& topic, const TopicEnds& ends, const std::string& host,
                                  bool report);
  void cannot_connect(const TopicConfig& topic, const TopicEnds& ends, const TopicEnd& a, const TopicEnd& b,
                      const std::string& why, const std::string& use);
  static void select_host_transport(TopicConfig& topic, const SystemConfig& config);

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
  std::map<std::string, std::vector<TopicUse>> topic_uses_;
  std::map<std::string, std::vector<TopicUse>> disabled_topic_uses_;
  std::map<std::string, TopicSection> topic_sections_;
  std::map<std::string, std::string> wired_lines_;
};

}  // namespace compage::config
