// The lookups and names of the configuration types (compage/config.hpp).

#include <fmt/format.h>

#include "compage/config.hpp"
#include "text.hpp"

namespace compage {

std::string Origin::describe() const {
  return line > 0 ? fmt::format("{}:{}", file, line) : std::string("command line (--set)");
}

const HostConfig* SystemConfig::host_config(std::string_view host_name) const {
  for (const auto& h : hosts) {
    if (h.name == host_name) return &h;
  }
  return nullptr;
}

const TopicConfig* SystemConfig::topic(std::string_view topic_name) const {
  for (const auto& t : topics) {
    if (t.name == topic_name) return &t;
  }
  return nullptr;
}

const ProcessConfig* SystemConfig::process(std::string_view process_name) const {
  for (const auto& p : processes) {
    if (p.name == process_name) return &p;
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

const char* to_string(RestartPolicy policy) noexcept {
  switch (policy) {
    case RestartPolicy::never: return "never";
    case RestartPolicy::on_failure: return "on-failure";
    case RestartPolicy::always: return "always";
  }
  return "?";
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

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  return detail::did_you_mean(word, candidates);
}

}  // namespace compage
