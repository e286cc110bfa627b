// [host:NAME] sections: the machines of a multi-host system, the host this configuration is
// resolved for, and the DDS settings of that host.

#include <algorithm>

#include <fmt/format.h>

#include "builtin_keys.hpp"
#include "text.hpp"

namespace compage::config {

// Read before the instances: the first host is the default of instances without `host =`.
void Validator::read_host(const Section& section, SystemConfig& config) {
  const std::string name = section.name.substr(section.name.find(':') + 1);
  if (!is_instance_name(name)) {
    error(fmt::format("{}: [{}] host name '{}' must be letters, digits, '_' or '-'", where(section),
                      section.name, name));
    return;
  }
  HostConfig host;
  host.name = name;
  host.origin = {file_, section.line};
  for (const auto& s : section.settings) {
    const HostKey* key = find_key(host_keys(), s.key);
    if (key == nullptr) {
      unknown_key(section, s, {&host_schema()});
      continue;
    }
    if (const auto value = parse(section, s, key->parameter)) key->bind(*this, section, s, *value, host);
  }
  config.hosts.push_back(std::move(host));
}

// With two hosts or more: every host has an address of its own.
void Validator::check_host_addresses(const SystemConfig& config) {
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
      error(fmt::format("{}: [host:{}] address {} is also the address of host '{}'",
                        host_address_lines_[host.name], host.name, host.address, it->second));
    }
  }
}

// With hosts: every host is reachable, and the configuration is resolved for one of them.
void Validator::check_hosts(SystemConfig& config, const std::string& selected) {
  if (config.hosts.size() > 1) check_host_addresses(config);
  if (selected.empty()) {
    if (!config.hosts.empty()) config.host = config.hosts.front().name;
    return;
  }
  if (config.hosts.empty()) {
    error(fmt::format("--host {}: {} declares no hosts (add [host:{}] sections, see docs/placement.md)",
                      selected, file_, selected));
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
void Validator::resolve_dds(SystemConfig& config) {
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

}  // namespace compage::config
