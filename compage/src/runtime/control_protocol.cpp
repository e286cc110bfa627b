#include "control_protocol.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>

#include <fmt/format.h>

namespace compage::runtime {
namespace {

using namespace std::chrono_literals;

std::atomic<pid_t> this_launcher{0};

}  // namespace

std::string process_label(const std::string& process) {
  return process.empty() ? std::string("main") : process;
}

void set_control_launcher(pid_t launcher) noexcept {
  this_launcher.store(launcher);
}
pid_t control_launcher() noexcept {
  return this_launcher.load();
}

std::string control_topic(const std::string& host, const std::string& process, pid_t launcher) {
  std::string name = process_label(process);
  std::replace(name.begin(), name.end(), '#', '.');  // process names never hold '.'
  std::string topic = fmt::format("compage.control/{}/{}", host.empty() ? std::string("local") : host, name);
  if (launcher > 0) topic += fmt::format("/{}", launcher);
  return topic;
}

icom::TopicOptions control_options(const SystemConfig& config, const std::string& topic) {
  icom::TopicOptions options;
  options.name = topic;
  // Over shm the segment is 0600 and named after the user: only the same user can ask. A
  // multi-host system trusts its DDS network (no DDS Security here), see docs/placement.md.
  options.transport = config.hosts.size() > 1 ? icom::Transport::dds : icom::Transport::shm;
  options.pattern = icom::Pattern::req_rep;
  options.policy = icom::Policy::block;
  options.depth = 4;
  options.block_timeout = 200ms;
  options.reliability = icom::Reliability::reliable;
  return options;
}

}  // namespace compage::runtime
