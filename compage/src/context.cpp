#include "compage/component.hpp"

#include <fmt/format.h>

#include "compage/error.hpp"
#include "instance_core.hpp"

namespace compage {

const std::string& Context::instance_name() const noexcept { return core_->config().name; }
const std::string& Context::component_name() const noexcept { return core_->config().component; }
std::size_t Context::replica() const noexcept { return core_->config().replica; }
std::size_t Context::replicas() const noexcept { return core_->config().replicas; }
const ParameterSet& Context::parameters() const noexcept { return core_->config().parameters; }
spdlog::logger& Context::log() const noexcept { return core_->log(); }
std::shared_ptr<spdlog::logger> Context::logger() const noexcept { return core_->logger(); }
std::stop_token Context::stop_token() const noexcept { return core_->token(); }
Duration Context::period() const noexcept { return core_->config().period; }
LoopStatistics Context::statistics() const { return core_->recorder().snapshot(); }
LoopRecorder& Context::recorder() const noexcept { return core_->recorder(); }
void Context::request_stop() noexcept { core_->request_stop(); }
void Context::request_system_stop() noexcept { core_->request_system_stop(); }

icom::Domain& Context::domain() const noexcept { return core_->domain(); }

void Context::track(std::string_view port, PortKind kind, icom::EndpointMonitor monitor) const {
  core_->track({std::string(port), kind, std::move(monitor)});
}

icom::TopicOptions Context::topic_options(std::string_view port, PortKind kind, std::string_view type) const {
  const InstanceConfig& instance = core_->config();
  const Port* declared = nullptr;
  for (const auto& p : *instance.info->ports) {
    if (p.name == port) declared = &p;
  }
  if (declared == nullptr) {
    throw Error(fmt::format("[{}] component '{}' opens port '{}', which its ports() does not declare", instance.name,
                            instance.component, port));
  }
  if (declared->kind != kind || declared->type != type) {
    throw Error(fmt::format("[{}] port '{}' is declared as {} of '{}' but opened as {} of '{}'", instance.name, port,
                            to_string(declared->kind), declared->type, to_string(kind), type));
  }
  const auto wired = instance.wiring.find(port);
  if (wired == instance.wiring.end()) {
    throw Error(fmt::format("[{}] port '{}' is not wired to a topic", instance.name, port));
  }
  const TopicConfig* topic = core_->system().topic(wired->second);
  if (topic == nullptr) throw Error(fmt::format("[{}] topic '{}' of port '{}' is unknown", instance.name, wired->second, port));
  icom::TopicOptions options = topic->options;
  // PUB-SUB across hosts: this host's writers also publish over DDS for the other hosts.
  options.bridge_dds = topic->bridge_dds && kind == PortKind::publisher && options.transport != icom::Transport::dds;
  if (const auto wait = instance.waits.find(port); wait != instance.waits.end()) options.wait = wait->second;
  return options;
}

bool Context::sleep_until(Clock::time_point deadline) const { return core_->sleep_until(deadline); }
bool Context::sleep_for(Duration duration) const { return core_->sleep_until(Clock::now() + duration); }

void Context::run_periodic(PeriodicComponent& component) {
  const Duration period = core_->config().period;
  LoopRecorder& recorder = core_->recorder();
  // Deadlines are absolute (start + k * period), so the period never drifts; a late
  // iteration skips the deadlines it missed rather than bursting to catch up.
  Clock::time_point deadline = Clock::now();
  while (!stop_requested()) {
    const auto start = Clock::now();
    component.step();
    const auto end = Clock::now();
    recorder.record(deadline, start, end);
    deadline += period;
    if (end > deadline) {
      recorder.count_overrun();
      deadline += period * ((end - deadline) / period + 1);
    }
    if (!core_->sleep_until(deadline)) break;
  }
}

}  // namespace compage
