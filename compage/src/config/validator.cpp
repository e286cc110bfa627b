// The validator's frame: the order in which sections are read, --set overrides, and what
// every section shares (where a setting is, parsing against a schema, unknown keys).

#include "validator.hpp"

#include <algorithm>
#include <cctype>

#include <fmt/format.h>

#include "compage/error.hpp"
#include "ini_document.hpp"
#include "text.hpp"

namespace compage {
namespace config {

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

std::string Validator::where(const Setting& s) const {
  return s.line > 0 ? fmt::format("{}:{}", file_, s.line)
                    : fmt::format("command line (--set {})", s.override_text);
}

std::string Validator::where(const Section& s) const {
  return fmt::format("{}:{}", file_, s.line);
}

std::optional<Value> Validator::parse(const Section& section, const Setting& s, const Parameter& p) {
  try {
    return p.parse(s.value);
  } catch (const Error& e) {
    error(fmt::format("{}: [{}] {}: {}", where(s), section.name, s.key, e.what()));
    return std::nullopt;
  }
}

void Validator::unknown_key(const Section& section, const Setting& s,
                            const std::vector<const Schema*>& schemas, const std::string& extra) {
  std::vector<std::string> known;
  for (const auto* schema : schemas) {
    for (const auto& p : *schema) known.push_back(p.name());
  }
  error(fmt::format("{}: [{}] unknown key '{}'{}{}", where(s), section.name, s.key,
                    detail::did_you_mean(s.key, known), extra));
}

namespace {

// The section a `--set TARGET.key=value` is for: by section or instance name; [system] and
// [dds] are added when the file has none. nullptr when there is no such section.
Section* override_target(std::vector<Section>& sections, const std::string& target,
                         std::vector<std::string>& targets) {
  Section* found = nullptr;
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
  return found;
}

// The override replaces the key where the section has it, or is added to it.
void override_setting(Section& section, const std::string& key, const std::string& value,
                      const std::string& text) {
  auto it = std::find_if(section.settings.begin(), section.settings.end(),
                         [&](const Setting& s) { return s.key == key; });
  if (it == section.settings.end()) {
    section.settings.push_back({key, value, 0, text});
    return;
  }
  it->value = value;
  it->line = 0;
  it->override_text = text;
}

}  // namespace

void Validator::apply_overrides(std::vector<Section>& sections, const std::vector<std::string>& overrides) {
  for (const auto& text : overrides) {
    const auto eq = text.find('=');
    const auto dot = text.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq) {
      error(fmt::format("command line: --set '{}' must look like instance.key=value (or system.key=value)",
                        text));
      continue;
    }
    const std::string target(detail::trim(std::string_view(text).substr(0, dot)));
    const std::string key(detail::trim(std::string_view(text).substr(dot + 1, eq - dot - 1)));
    const std::string value(detail::trim(std::string_view(text).substr(eq + 1)));
    std::vector<std::string> targets;
    Section* found = override_target(sections, target, targets);
    if (found == nullptr) {
      error(fmt::format("command line: --set '{}': no instance '{}' in {}{}", text, target, file_,
                        detail::did_you_mean(target, targets)));
      continue;
    }
    override_setting(*found, key, value, text);
  }
}

SystemConfig Validator::build(std::vector<Section> sections, const ConfigOptions& options) {
  SystemConfig config;
  config.file = file_;
  if (auto stem = std::filesystem::path(file_).stem().string(); !stem.empty()) config.name = stem;
  apply_overrides(sections, options.overrides);
  // [system] first: its log level and failure policy are the instances' defaults.
  for (const auto& section : sections) {
    if (section.name == "system") read_system(section, config);
  }
  for (const auto& section : sections) {
    if (section.name.rfind("host:", 0) == 0) read_host(section, config);
  }
  check_hosts(config, options.host);
  read_sections(sections, config);
  build_processes(config);
  check_topics(config);
  resolve_dds(config);
  if (errors_.empty()) check_something_runs(config);
  if (!errors_.empty()) throw Error(detail::join(errors_, "\n"));
  return config;
}

// Every section but [system] and [host:NAME] (read first), in file order.
void Validator::read_sections(const std::vector<Section>& sections, SystemConfig& config) {
  for (const auto& section : sections) {
    if (section.name == "system" || section.name.rfind("host:", 0) == 0) continue;
    if (section.name == "dds") {
      read_dds(section, config);
    } else if (section.name.rfind("topic:", 0) == 0) {
      read_topic(section);
    } else if (section.name.rfind("process:", 0) == 0) {
      read_process_section(section);
    } else if (const auto colon = section.name.find(':'); colon == std::string::npos || colon == 0) {
      error(
          fmt::format("{}: unknown section [{}]: expected [system], [dds], [topic:NAME], [process:NAME], "
                      "[host:NAME] or [component:instance]{}",
                      where(section), section.name, detail::did_you_mean(section.name, {"system", "dds"})));
    } else {
      read_instance(section, config);
    }
  }
}

// What `compage run` refuses is refused here too, so that `validate` says it first: a
// system without an enabled instance, and a host on which no enabled instance runs.
void Validator::check_something_runs(const SystemConfig& config) {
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

namespace {

std::vector<Section> to_sections(const detail::IniDocument& document) {
  std::vector<Section> out;
  for (const auto& s : document.sections) {
    Section section{s.name, s.line, {}};
    for (const auto& e : s.entries) section.settings.push_back({e.key, e.value, e.line, {}});
    out.push_back(std::move(section));
  }
  return out;
}

}  // namespace
}  // namespace config

SystemConfig parse_system_config(std::string_view text, const std::string& name,
                                 const ComponentRegistry& registry, const ConfigOptions& options) {
  const auto document = detail::parse_ini(text, name);
  return config::Validator(name, registry).build(config::to_sections(document), options);
}

SystemConfig load_system_config(const std::filesystem::path& file, const ComponentRegistry& registry,
                                const ConfigOptions& options) {
  const auto document = detail::read_ini_file(file);
  return config::Validator(file.string(), registry).build(config::to_sections(document), options);
}

}  // namespace compage
