// compage::run and compage::run_process_group (compage/runner.hpp): the checks a run makes
// before anything starts, then the supervisor (process groups) or this process alone.

#include "compage/runner.hpp"

#include <sys/prctl.h>
#include <unistd.h>
#include <csignal>

#include <cstdio>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "child_command.hpp"
#include "child_note.hpp"
#include "compage/error.hpp"
#include "compage/registry.hpp"
#include "control_protocol.hpp"
#include "in_process.hpp"
#include "janitor.hpp"
#include "run_lock.hpp"
#include "signal_waiter.hpp"
#include "supervisor.hpp"

namespace compage {
namespace {

namespace fs = std::filesystem;

// The part of `loaded` this run starts, or why there is none.
SystemConfig part_to_run(const SystemConfig& loaded, const RunOptions& options) {
  const std::string file = options.file.string();
  if (loaded.hosts.size() > 1 && options.host.empty()) {
    std::vector<std::string> names;
    for (const auto& h : loaded.hosts) names.push_back(h.name);
    throw Error(fmt::format(
        "{}: system '{}' runs on {} hosts ({}): start each part with `compage run {} --host NAME` "
        "on its machine",
        file, loaded.name, names.size(), fmt::join(names, ", "), file));
  }
  SystemConfig config = part_on_host(loaded);
  if (config.instances.empty()) {
    throw Error(config.host.empty() || config.hosts.size() < 2
                    ? fmt::format("{}: no enabled instance to run", file)
                    : fmt::format("{}: no enabled instance runs on host '{}'", file, config.host));
  }
  return config;
}

// One run per system, host and user, unless the runs join on purpose (docs/placement.md).
std::unique_ptr<runtime::RunLock> lock_run(const SystemConfig& config, const RunOptions& options) {
  // The parts of a multi-host system are runs of their own (tests run them on one machine).
  const std::string run = config.hosts.size() > 1 ? config.name + "." + config.host : config.name;
  try {
    return std::make_unique<runtime::RunLock>(run, config.join || options.join);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", options.file.string(), e.what()));
  }
}

// What every process group's process is started with (runtime::Supervisor adds the rest).
runtime::ChildCommand child_command(const RunOptions& options) {
  runtime::ChildCommand child;
  if (!options.executable.empty()) {
    child.executable = options.executable.string();
  } else {
    std::error_code ec;
    child.executable = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec)
      throw std::runtime_error(fmt::format("cannot find this program (/proc/self/exe): {}", ec.message()));
  }
  child.file = fs::absolute(options.file).string();
  for (const auto& p : options.plugin_paths) child.plugin_paths.push_back(p.string());
  child.overrides = options.overrides;
  child.host = options.host;
  return child;
}

// The instances of process group `group` on this host, or an Error naming the groups there are.
SystemConfig group_part(const SystemConfig& loaded, const std::string& file, const std::string& group) {
  if (loaded.process(group) == nullptr) {
    std::vector<std::string> names;
    for (const auto& p : loaded.processes) names.push_back(p.name);
    throw Error(fmt::format("{}: no process group '{}'{}", file, group, did_you_mean(group, names)));
  }
  SystemConfig config = part_on_host(loaded);
  std::erase_if(config.instances, [&](const InstanceConfig& i) { return i.process != group; });
  return config;
}

}  // namespace

SystemConfig load_system(const RunOptions& options) {
  // A plugin may start threads while it is opened (OpenBLAS, which OpenCV pulls in, starts its
  // pool): block the stop signals first, so that those threads inherit the mask and a SIGINT or
  // SIGTERM reaches run()'s waiter instead of killing the process through their default action.
  runtime::block_stop_signals();
  // Only the plugins whose components the .ini uses are opened (ComponentRegistry::index):
  // every process of a system starts without loading, say, OpenCV for a plugin it never uses.
  auto& registry = ComponentRegistry::global();
  (void)registry.index(default_plugin_search_path(options.plugin_paths));
  ConfigOptions config_options;
  config_options.overrides = options.overrides;
  config_options.host = options.host;
  return load_system_config(options.file, registry, config_options);
}

int run(const SystemConfig& loaded, const RunOptions& options) {
  const SystemConfig config = part_to_run(loaded, options);
  const auto lock = lock_run(config, options);
  // On one host, this run's control topics carry its pid: status finds each run's own.
  if (config.hosts.size() <= 1) runtime::set_control_launcher(::getpid());
  if (!config.processes.empty()) {
    runtime::Supervisor supervisor(config, child_command(options), lock.get(), options.stop);
    return supervisor.run();
  }
  runtime::InProcessOptions in_process;
  // An exit at once (a second signal) runs no destructor: remove what this run owns first.
  in_process.before_exit = [&config, &lock] {
    runtime::remove_owned_segments(config);
    runtime::release_run_lock(lock->fd(), lock->path().c_str());
  };
  in_process.stop = options.stop;
  return runtime::run_in_process(config, in_process).exit_code;
}

int run_process_group(const std::vector<std::string>& arguments) {
  const auto command = runtime::ChildCommand::parse(arguments);
  // Dies with the launcher (set before exec too; this covers a launcher that died before).
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (command.parent_pid != 0 && ::getppid() != command.parent_pid) {
    fmt::print(stderr, "compage: error: process group '{}': the launcher (pid {}) is gone\n", command.group,
               command.parent_pid);
    return 1;
  }
  RunOptions options;
  options.file = command.file;
  options.overrides = command.overrides;
  options.plugin_paths.assign(command.plugin_paths.begin(), command.plugin_paths.end());
  options.host = command.host;
  const SystemConfig config = group_part(load_system(options), command.file, command.group);
  if (config.hosts.size() <= 1) runtime::set_control_launcher(command.parent_pid);
  runtime::install_crash_handlers(command.crash_fd);
  runtime::InProcessOptions in_process;
  in_process.group = command.group;
  const auto result = runtime::run_in_process(config, in_process);
  // An instance here asked the whole system to stop: the launcher stops the other processes
  // too when it reads this (supervisor.cpp, read_child_note).
  if (!result.system_stop_by.empty()) runtime::note_system_stop(result.system_stop_by);
  return result.exit_code;
}

}  // namespace compage
