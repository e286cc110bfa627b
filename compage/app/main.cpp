// compage: list plugins, print a component's default configuration, validate and run systems.
//
// Exit codes: 0 success; 1 the system failed at run time (an instance failed, or did not
// stop); 2 bad command line, bad configuration, or a component that failed to initialise.

#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <sys/prctl.h>
#include <unistd.h>
#include <csignal>

#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <icom/error.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "compage/component.hpp"
#include "compage/config.hpp"
#include "compage/error.hpp"
#include "compage/registry.hpp"
#include "compage/system.hpp"
#include "runtime/control.hpp"
#include "graph.hpp"
#include "runtime/launcher.hpp"
#include "runtime/run_lock.hpp"
#include "runtime/signal_waiter.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int exit_ok = 0;
constexpr int exit_runtime_failure = 1;
constexpr int exit_bad_input = 2;

struct PluginOptions {
  std::vector<std::string> paths;
  void add_to(CLI::App& app) {
    app.add_option("-P,--plugin-path", paths,
                   "directory to search for plugins first (repeatable); then COMPAGE_PLUGIN_PATH, "
                   "then the lib/compage folder next to this program, then the install prefix")
        ->allow_extra_args(false)
        ->check(CLI::ExistingDirectory);  // a typo or a plugin file given here is an error
  }
  std::vector<fs::path> search_path() const {
    std::vector<fs::path> extra(paths.begin(), paths.end());
    return compage::default_plugin_search_path(extra);
  }
};

compage::ComponentRegistry& load_plugins(const PluginOptions& plugins, bool quiet_failures) {
  auto& registry = compage::ComponentRegistry::global();
  const auto report = registry.scan(plugins.search_path());
  if (!quiet_failures) {
    for (const auto& failure : report.failures) fmt::print(stderr, "compage: warning: {}\n", failure.message);
  }
  return registry;
}

void print_error(const std::string& message) { fmt::print(stderr, "compage: error: {}\n", message); }

int command_list(const PluginOptions& plugins) {
  auto& registry = compage::ComponentRegistry::global();
  const auto search_path = plugins.search_path();
  const auto report = registry.scan(search_path);
  fmt::print("plugin search path:\n");
  for (const auto& dir : search_path) {
    std::error_code ec;
    fmt::print("  {}{}\n", dir.string(), fs::is_directory(dir, ec) ? "" : "  (missing)");
  }
  const auto components = registry.components();
  std::set<std::string> files;
  for (const auto& c : components) files.insert(c.plugin.string());
  for (const auto& file : files) {
    fmt::print("\n{}\n", file.empty() ? std::string("(linked into compage)") : file);
    for (const auto& c : components) {
      if (c.plugin.string() != file) continue;
      fmt::print("  {:<20} {:<12} {}\n", c.name, c.periodic ? "periodic" : "free-running", c.summary);
    }
  }
  if (components.empty()) fmt::print("\nno components found\n");
  for (const auto& failure : report.failures) fmt::print(stderr, "\ncompage: error: {}\n", failure.message);
  return report.failures.empty() ? exit_ok : exit_runtime_failure;
}

int command_config(const PluginOptions& plugins, const std::string& name) {
  auto& registry = load_plugins(plugins, true);
  const auto components = registry.components();
  std::vector<const compage::ComponentInfo*> selected;
  for (const auto& c : components) {
    if (c.name == name || c.plugin.stem().string() == name || c.plugin.filename().string() == name) {
      selected.push_back(registry.find(c.name));
    }
  }
  if (selected.empty()) {
    std::vector<std::string> candidates = registry.names();
    for (const auto& c : components) candidates.push_back(c.plugin.stem().string());
    const std::string hint = compage::did_you_mean(name, candidates);
    print_error(fmt::format("no component or plugin named '{}'{}; `compage list` shows what is available", name, hint));
    for (const auto& failure : registry.failures()) fmt::print(stderr, "  note: {}\n", failure.message);
    return exit_bad_input;
  }
  for (std::size_t i = 0; i < selected.size(); ++i) {
    if (i != 0) fmt::print("\n");
    fmt::print("{}", compage::default_section(*selected[i]));
  }
  return exit_ok;
}

int command_reference(const PluginOptions& plugins, bool with_components) {
  fmt::print("### [system]\n\n{}\n", compage::markdown_table(compage::system_schema()));
  fmt::print("### Every instance section `[component:instance]`\n\n{}\n",
             compage::markdown_table(compage::builtin_instance_schema()));
  fmt::print("### Periodic instances only\n\n{}\n", compage::markdown_table(compage::periodic_schema()));
  fmt::print("### Ports of an instance\n\n| key | value |\n|---|---|\n"
             "| `out.PORT` | topic of an output port (publisher, pusher, requester); default `INSTANCE/PORT` |\n"
             "| `in.PORT` | topic of an input port (subscriber, puller, replier); required |\n"
             "| `wait.PORT` | the endpoint's wait strategy: block, spin_then_block, busy_poll |\n\n");
  fmt::print("### [topic:NAME]\n\n{}\nand icom's topic keys: {} (see icom.md).\n",
             compage::markdown_table(compage::topic_schema()), icom::option_keys());
  fmt::print("\n### [process:NAME]\n\nThe restart policy of a process group (also settable on its instances; see "
             "placement.md).\n\n{}",
             compage::markdown_table(compage::process_schema()));
  fmt::print("\n### [host:NAME]\n\nA machine of a multi-host system (`host = NAME` on instances; `compage run FILE "
             "--host NAME` on each machine; see placement.md).\n\n{}",
             compage::markdown_table(compage::host_schema()));
  fmt::print("\n### [dds]\n\nicom's DDS settings (icom::set_dds_option): {} (see icom.md).\n",
             icom::dds_option_keys());
  if (with_components) {
    auto& registry = load_plugins(plugins, true);
    for (const auto& c : registry.components()) {
      fmt::print("\n### `{}` ({}) - {}\n\n", c.name, c.periodic ? "periodic" : "free-running", c.summary);
      fmt::print("{}", c.schema->empty() ? std::string("No parameters.\n") : compage::markdown_table(*c.schema));
    }
  }
  return exit_ok;
}

struct RunOptions {
  std::string file;
  std::vector<std::string> overrides;
  std::string log_level;
  std::string duration;
  std::string host;       // --host: the part of a multi-host system to run
  std::string group;      // run-group: the process group to run
  int parent_pid = 0;     // run-group: the launcher; this process exits if it is not its parent
  int crash_fd = -1;      // run-group: where a fatal signal's handler names the instance
  bool join = false;      // run --join: meet a run of the same system already on this host
};

std::vector<std::string> all_overrides(const RunOptions& options) {
  std::vector<std::string> overrides;
  if (!options.log_level.empty()) overrides.push_back("system.log_level=" + options.log_level);
  if (!options.duration.empty()) overrides.push_back("system.duration=" + options.duration);
  overrides.insert(overrides.end(), options.overrides.begin(), options.overrides.end());
  return overrides;
}

compage::SystemConfig load(const PluginOptions& plugins, const RunOptions& options) {
  // Only the plugins whose components the .ini uses are opened (ComponentRegistry::index):
  // every process of a system starts without loading, say, OpenCV for a plugin it never uses.
  auto& registry = compage::ComponentRegistry::global();
  (void)registry.index(plugins.search_path());
  compage::ConfigOptions config_options;
  config_options.overrides = all_overrides(options);
  config_options.host = options.host;
  return compage::load_system_config(options.file, registry, config_options);
}

int command_validate(const PluginOptions& plugins, const RunOptions& options) {
  try {
    const auto config = load(plugins, options);
    fmt::print("{}: ok: system '{}' with {} instance{}{}\n", options.file, config.name, config.instances.size(),
               config.instances.size() == 1 ? "" : "s",
               config.hosts.size() > 1 ? fmt::format(" on {} hosts", config.hosts.size()) : std::string());
    for (const auto& host : config.hosts) {
      fmt::print("  host {:<29} address {}, DDS interfaces {}\n", host.name,
                 host.address.empty() ? std::string("(none)") : host.address,
                 host.interfaces.empty() ? (host.address.empty() ? std::string("(default)") : host.address)
                                         : fmt::format("{}", fmt::join(host.interfaces, ", ")));
    }
    for (const auto& instance : config.instances) {
      fmt::print("  {:<24} {:<16} {}{}{}\n", instance.name, instance.component,
                 instance.period.count() > 0
                     ? fmt::format("every {}", compage::format_value(compage::Value(instance.period)))
                     : std::string("free-running"),
                 instance.process.empty() ? std::string() : fmt::format(", process {}", instance.process),
                 config.hosts.size() > 1 ? fmt::format(", host {}", instance.host) : std::string());
    }
    for (const auto& process : config.processes) {
      fmt::print("  process {:<28} restart {}, backoff {}, max_restarts {}: {}\n", process.name,
                 compage::to_string(process.restart),
                 compage::format_value(compage::Value(process.restart_backoff)), process.max_restarts,
                 fmt::join(process.instances, ", "));
    }
    for (const auto& topic : config.topics) {
      std::string transport(icom::to_string(topic.options.transport));
      if (config.hosts.size() > 1) {
        std::vector<std::string> parts;
        for (const auto& [host, t] : topic.host_transports) parts.push_back(fmt::format("{} on {}", icom::to_string(t), host));
        transport = fmt::format("{}{}", fmt::join(parts, ", "), topic.bridge_dds ? " (bridged to dds)" : "");
      }
      fmt::print("  topic {:<30} {:<9} {:<8} depth {} {}{}\n", topic.name, icom::to_string(topic.options.pattern),
                 transport, topic.options.depth, icom::to_string(topic.options.policy),
                 topic.external ? ", external" : "");
    }
    return exit_ok;
  } catch (const compage::Error& e) {
    print_error(e.what());
    return exit_bad_input;
  }
}

// `compage graph`: the system as Graphviz DOT (stdout or -o), and/or as SVG through `dot`.
int command_graph(const PluginOptions& plugins, const RunOptions& options, const std::string& dot_file,
                  const std::string& svg_file) {
  compage::SystemConfig config;
  try {
    config = load(plugins, options);
  } catch (const compage::Error& e) {
    print_error(e.what());
    return exit_bad_input;
  }
  compage::cli::GraphOptions graph_options;
  graph_options.only_host = options.host;
  const std::string dot = compage::cli::graph_dot(config, graph_options);
  if (!dot_file.empty()) {
    std::FILE* out = std::fopen(dot_file.c_str(), "wb");
    const bool written = out != nullptr && std::fwrite(dot.data(), 1, dot.size(), out) == dot.size();
    if (out == nullptr || std::fclose(out) != 0 || !written) {
      print_error(fmt::format("cannot write {}: {}", dot_file, std::strerror(errno)));
      return exit_runtime_failure;
    }
  } else if (svg_file.empty()) {
    if (std::fwrite(dot.data(), 1, dot.size(), stdout) != dot.size() || std::fflush(stdout) != 0) {
      print_error(fmt::format("cannot write the graph to standard output: {}", std::strerror(errno)));
      return exit_runtime_failure;
    }
  }
  if (svg_file.empty()) return exit_ok;
  try {
    compage::cli::render_svg(dot, svg_file);
  } catch (const compage::cli::DotNotFound& e) {
    print_error(e.what());
    return exit_bad_input;
  } catch (const std::exception& e) {
    print_error(e.what());
    return exit_runtime_failure;
  }
  return exit_ok;
}

int run_system(const std::string& group, compage::SystemConfig config, std::function<void()> before_exit = {},
               std::string* system_stop_by = nullptr);

int command_run(const PluginOptions& plugins, const RunOptions& options) {
  compage::SystemConfig config;
  try {
    config = load(plugins, options);
  } catch (const compage::Error& e) {
    print_error(e.what());
    return exit_bad_input;
  }
  if (config.hosts.size() > 1 && options.host.empty()) {
    std::vector<std::string> names;
    for (const auto& h : config.hosts) names.push_back(h.name);
    print_error(fmt::format("{}: system '{}' runs on {} hosts ({}): start each part with `compage run {} --host NAME` "
                            "on its machine",
                            options.file, config.name, names.size(), fmt::join(names, ", "), options.file));
    return exit_bad_input;
  }
  config = compage::part_on_host(config);
  if (config.instances.empty()) {
    print_error(config.host.empty() || config.hosts.size() < 2
                    ? fmt::format("{}: no enabled instance to run", options.file)
                    : fmt::format("{}: no enabled instance runs on host '{}'", options.file, config.host));
    return exit_bad_input;
  }
  // One run per system, host and user, unless the runs join on purpose (docs/placement.md).
  std::unique_ptr<compage::runtime::RunLock> lock;
  try {
    // The parts of a multi-host system are runs of their own (tests run them on one machine).
    const std::string run = config.hosts.size() > 1 ? config.name + "." + config.host : config.name;
    lock = std::make_unique<compage::runtime::RunLock>(run, config.join || options.join);
  } catch (const compage::Error& e) {
    print_error(fmt::format("{}: {}", options.file, e.what()));
    return exit_bad_input;
  }
  // On one host, this run's control topics carry its pid: status finds each run's own.
  if (config.hosts.size() <= 1) compage::runtime::set_control_launcher(::getpid());
  if (!config.processes.empty()) {
    compage::runtime::ChildCommand child;
    std::error_code ec;
    child.executable = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec) {
      print_error(fmt::format("cannot find this program (/proc/self/exe): {}", ec.message()));
      return exit_runtime_failure;
    }
    child.file = fs::absolute(options.file).string();
    child.plugin_paths = plugins.paths;
    child.overrides = all_overrides(options);
    child.host = options.host;
    return compage::runtime::run_launcher(config, child, lock.get());
  }
  // An exit at once (a second signal) runs no destructor: remove what this run owns first.
  const auto before_exit = [&config, &lock] {
    compage::runtime::remove_owned_segments(config);
    compage::runtime::release_run_lock(lock->fd(), lock->path().c_str());
  };
  return run_system(options.group, config, before_exit);
}

// Runs `config`'s instances in this process until a signal, the duration, or all done.
// `group`: this is a child of a launcher running that process group.
int run_system(const std::string& group, compage::SystemConfig config, std::function<void()> before_exit,
               std::string* system_stop_by) {
  // The waiter thread and this one share `running` under a lock: a signal that arrives before
  // the system exists is remembered rather than lost, and one that arrives while the system
  // is destroyed never reaches it.
  std::mutex running_mutex;
  compage::System* running = nullptr;
  bool stop_signalled = false;
  const auto set_running = [&](compage::System* system) {
    const std::scoped_lock lock(running_mutex);
    running = system;
    if (running != nullptr && stop_signalled) running->request_stop();
  };
  // Blocks SIGINT/SIGTERM before any instance thread exists, so only the waiter sees them.
  compage::runtime::SignalWaiter signals(
      [&](int sig) {
        // Diagnostics go to stderr, like the system's log.
        fmt::print(stderr, "compage: received {}, stopping (send it again to exit at once)\n",
                   sig == SIGINT ? "SIGINT" : "SIGTERM");
        std::fflush(stderr);
        const std::scoped_lock lock(running_mutex);
        stop_signalled = true;
        if (running != nullptr) running->request_stop();
      },
      before_exit);
  spdlog::sink_ptr sink;
  if (!group.empty()) {
    sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    sink->set_pattern(compage::runtime::child_log_pattern(group));
  }
  compage::System system(config, sink);
  set_running(&system);
  try {
    system.start();
  } catch (const compage::Error& e) {
    set_running(nullptr);
    {
      // A stop signal while the instances were being constructed shuts the domain down, and
      // the constructor that was running fails with it: that is a stop, not a failure.
      const std::scoped_lock lock(running_mutex);
      if (stop_signalled) {
        fmt::print(stderr, "compage: stopped before every instance was constructed\n");
        return exit_ok;
      }
    }
    print_error(e.what());
    return exit_bad_input;
  }
  std::unique_ptr<compage::runtime::ControlServer> control;  // destroyed before the system
  try {
    control = std::make_unique<compage::runtime::ControlServer>(system.config(), group,
                                                            compage::runtime::ProcessReport{&system, {}});
  } catch (const std::exception& e) {
    fmt::print(stderr, "compage: warning: no control endpoint (`compage status` will not see this process): {}\n",
               e.what());
  }
  system.wait();
  control.reset();
  const auto report = system.stop();
  if (system_stop_by != nullptr) *system_stop_by = system.system_stop_requested_by();
  set_running(nullptr);
  for (const auto& name : report.failed) {
    fmt::print(stderr, "compage: instance '{}' failed: {}\n", name, system.status(name).error);
  }
  for (const auto& name : report.not_stopped) {
    fmt::print(stderr, "compage: instance '{}' did not stop (its loop ignores the stop request)\n", name);
  }
  if (!report.not_stopped.empty()) {
    // A thread that would not stop is still running: leave without running static destructors
    // (and remove what this run owns first).
    if (before_exit) before_exit();
    std::fflush(nullptr);
    std::_Exit(exit_runtime_failure);
  }
  return report.clean() ? exit_ok : exit_runtime_failure;
}

struct StatusOptions {
  bool json = false;
  double watch = -1;  // seconds between refreshes; < 0: once
  std::string timeout;  // empty: 1 s, or 3 s with hosts (DDS discovery comes first)
};

// `compage status FILE`: asks every process of the running system (on every host) for its
// status and shows it, once or refreshing.
int command_status(const PluginOptions& plugins, const RunOptions& options, const StatusOptions& status) {
  std::mutex mutex;
  std::condition_variable cv;
  bool stop = false;
  compage::runtime::SignalWaiter signals([&](int) {
    const std::scoped_lock lock(mutex);
    stop = true;
    cv.notify_all();
  });
  compage::SystemConfig config;
  std::chrono::milliseconds timeout{};
  try {
    config = load(plugins, options);
    const std::string text = !status.timeout.empty() ? status.timeout : config.hosts.size() > 1 ? "3s" : "1s";
    timeout = std::chrono::duration_cast<std::chrono::milliseconds>(icom::parse_duration(text));
  } catch (const compage::Error& e) {
    print_error(e.what());
    return exit_bad_input;
  } catch (const icom::Error& e) {
    print_error(fmt::format("--timeout {}: {}", status.timeout, e.what()));
    return exit_bad_input;
  }
  if (timeout.count() <= 0) {
    print_error(fmt::format("--timeout {}: must be longer than 0", status.timeout));
    return exit_bad_input;
  }
  for (;;) {
    const auto doc = compage::runtime::query_status(config, timeout);
    bool any = false;
    for (const auto& p : doc["processes"]) any = any || p.value("reachable", false);
    if (status.watch >= 0) fmt::print("\x1b[H\x1b[2J");
    fmt::print("{}\n", status.json ? doc.dump(2) : compage::runtime::format_status(doc));
    std::fflush(stdout);
    if (status.watch < 0) {
      if (!any) print_error(fmt::format("system '{}' is not running: no process answered", config.name));
      return any ? exit_ok : exit_runtime_failure;
    }
    std::unique_lock lock(mutex);
    if (cv.wait_for(lock, std::chrono::duration<double>(std::max(status.watch, 0.1)), [&] { return stop; })) return exit_ok;
  }
}

// A fatal signal in a process group: name the instance whose thread it hit, and what it was
// doing, in the crash pipe the launcher reads after the death ("loop cam\n"). Then die of it.
int crash_fd = -1;
void on_fatal_signal(int sig) {
  const auto activity = compage::current_activity();
  if (crash_fd >= 0 && activity.instance != nullptr && activity.phase != nullptr) {
    char record[200];
    std::size_t n = 0;
    const auto put = [&](const char* text) {
      while (*text != '\0' && n < sizeof record - 1) record[n++] = *text++;
    };
    put(activity.phase);
    put(" ");
    put(activity.instance);
    record[n++] = '\n';
    (void)!::write(crash_fd, record, n);
  }
  // SA_RESETHAND restored the default action: raise() is delivered when this returns, and a
  // fault that returns here happens again.
  std::raise(sig);
}

void install_crash_handlers(int fd) {
  if (fd < 0 || ::fcntl(fd, F_SETFD, FD_CLOEXEC) != 0) return;  // not a valid descriptor
  crash_fd = fd;
  struct sigaction action {};
  action.sa_handler = on_fatal_signal;
  action.sa_flags = SA_RESETHAND;
  sigemptyset(&action.sa_mask);
  for (const int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::sigaction(sig, &action, nullptr);
}

// The hidden `run-group` subcommand: one process group of a system, started by the launcher.
int command_run_group(const PluginOptions& plugins, const RunOptions& options) {
  // Dies with the launcher (set before exec too; this covers a launcher that died before).
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (options.parent_pid != 0 && ::getppid() != options.parent_pid) {
    print_error(fmt::format("process group '{}': the launcher (pid {}) is gone", options.group, options.parent_pid));
    return exit_runtime_failure;
  }
  compage::SystemConfig config;
  try {
    config = load(plugins, options);
  } catch (const compage::Error& e) {
    print_error(e.what());
    return exit_bad_input;
  }
  if (config.process(options.group) == nullptr) {
    std::vector<std::string> names;
    for (const auto& p : config.processes) names.push_back(p.name);
    print_error(fmt::format("{}: no process group '{}'{}", options.file, options.group,
                            compage::did_you_mean(options.group, names)));
    return exit_bad_input;
  }
  config = compage::part_on_host(config);
  std::erase_if(config.instances, [&](const compage::InstanceConfig& i) { return i.process != options.group; });
  if (config.hosts.size() <= 1) compage::runtime::set_control_launcher(options.parent_pid);
  install_crash_handlers(options.crash_fd);
  std::string system_stop_by;
  const int code = run_system(options.group, std::move(config), {}, &system_stop_by);
  // An instance here asked the whole system to stop: the launcher stops the other processes
  // too when it reads this (launcher.cpp, stop_request_note).
  if (!system_stop_by.empty() && crash_fd >= 0) {
    const std::string record = "stop-system " + system_stop_by + "\n";
    (void)!::write(crash_fd, record.data(), record.size());
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"compage: component manager. Loads components from plugins, configures and runs whole systems "
               "described in one .ini file."};
  app.set_version_flag("--version", std::string("compage ") + "0.1.0 (ABI " + std::to_string(COMPAGE_ABI_VERSION) + ")");
  app.require_subcommand(1);

  PluginOptions plugins;
  RunOptions options;
  std::string component;

  auto* run = app.add_subcommand("run", "run a system until SIGINT/SIGTERM, its duration, or all instances are done");
  run->add_option("file", options.file, "the system's .ini file")->required();
  run->add_option("-s,--set", options.overrides, "override a key: instance.key=value or system.key=value (repeatable)")
      ->allow_extra_args(false);
  run->add_option("-l,--log-level", options.log_level, "default log level: trace, debug, info, warn, error, critical, off");
  run->add_option("-d,--duration", options.duration, "stop after this long (e.g. 10s, 500ms)");
  run->add_option("-H,--host", options.host, "run the part of a multi-host system placed on this [host:NAME]");
  run->add_flag("--join", options.join,
                "join a run of the same system already on this host (as [system] join = true); otherwise "
                "a second run is refused");
  plugins.add_to(*run);

  auto* run_group = app.add_subcommand("run-group", "internal: run one process group of a system (started by run)");
  run_group->group("");  // hidden
  run_group->add_option("file", options.file, "the system's .ini file")->required();
  run_group->add_option("--group", options.group, "the process group")->required();
  run_group->add_option("--parent-pid", options.parent_pid, "the launcher's pid");
  run_group->add_option("--host", options.host, "the host the launcher runs");
  run_group->add_option("--crash-fd", options.crash_fd, "where a fatal signal names the instance it hit");
  run_group->add_option("-s,--set", options.overrides, "override a key")->allow_extra_args(false);
  plugins.add_to(*run_group);

  auto* validate = app.add_subcommand("validate", "check a system's .ini file against the components' schemas, run nothing");
  validate->add_option("file", options.file, "the system's .ini file")->required();
  validate->add_option("-s,--set", options.overrides, "override a key, as for run (repeatable)")->allow_extra_args(false);
  validate->add_option("-H,--host", options.host, "resolve the transports and DDS settings for this [host:NAME]");
  plugins.add_to(*validate);

  StatusOptions status_options;
  auto* status = app.add_subcommand("status", "show a running system: every instance's host, process, pid, state, "
                                              "restarts, loop rate and jitter; every topic's rates, drops, latency");
  status->add_option("file", options.file, "the system's .ini file")->required();
  status->add_option("-H,--host", options.host, "the host this runs on, in a multi-host system");
  status->add_option("-s,--set", options.overrides, "override a key, as for run (repeatable)")->allow_extra_args(false);
  status->add_flag("--json", status_options.json, "machine-readable output (one JSON document)");
  status->add_option("-w,--watch", status_options.watch, "refresh every SECONDS until Ctrl-C")
      ->expected(0, 1)
      ->default_str("1");
  status->add_option("--timeout", status_options.timeout, "how long to wait for each process's reply (default 1s; 3s with hosts)");
  plugins.add_to(*status);

  auto* list = app.add_subcommand("list", "list the plugins found and the components they hold");
  plugins.add_to(*list);

  auto* config = app.add_subcommand("config", "print the documented default section of a component (or of every component of a plugin)");
  config->add_option("name", component, "component name, or plugin file name")->required();
  plugins.add_to(*config);

  std::string graph_dot_file;
  std::string graph_svg_file;
  auto* graph = app.add_subcommand(
      "graph", "draw a system as Graphviz DOT: instances by host and process, topics as edges");
  graph->add_option("file", options.file, "the system's .ini file")->required();
  graph->add_option("-o,--output", graph_dot_file, "write the DOT to this file (default: standard output)");
  graph->add_option("--svg", graph_svg_file, "also render it to this SVG file with Graphviz's `dot`");
  graph->add_option("-s,--set", options.overrides, "override a key, as for run (repeatable)")
      ->allow_extra_args(false);
  graph->add_option("-H,--host", options.host,
                    "draw only the part of a multi-host system placed on this [host:NAME]");
  plugins.add_to(*graph);

  bool with_components = false;
  auto* reference = app.add_subcommand("reference", "print the configuration reference (Markdown) of the built-in keys");
  reference->add_flag("--components", with_components, "also every loaded component's parameters");
  plugins.add_to(*reference);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    (void)app.exit(e);
    return exit_bad_input;
  }
  try {
    if (*run) return command_run(plugins, options);
    if (*run_group) return command_run_group(plugins, options);
    if (*validate) return command_validate(plugins, options);
    if (*status) {
      if (status->count("--watch") > 0 && status_options.watch < 0) status_options.watch = 1;
      return command_status(plugins, options, status_options);
    }
    if (*graph) return command_graph(plugins, options, graph_dot_file, graph_svg_file);
    if (*list) return command_list(plugins);
    if (*config) return command_config(plugins, component);
    if (*reference) return command_reference(plugins, with_components);
  } catch (const compage::Error& e) {
    print_error(e.what());
    return exit_bad_input;
  } catch (const std::exception& e) {
    print_error(e.what());
    return exit_runtime_failure;
  }
  return exit_bad_input;
}
