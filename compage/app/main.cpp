// compage: list plugins, print a component's default configuration, validate and run systems.
//
// Exit codes: 0 success; 1 the system failed at run time (an instance failed, or did not
// stop); 2 bad command line, bad configuration, or a component that failed to initialise.

#include <CLI/CLI.hpp>

#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <icom/error.hpp>

#include "compage/component.hpp"
#include "compage/config.hpp"
#include "compage/error.hpp"
#include "compage/registry.hpp"
#include "compage/runner.hpp"
#include "graph.hpp"
#include "runtime/signal_waiter.hpp"
#include "runtime/status_query.hpp"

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
  fmt::print("{}", compage::builtin_reference());
  if (with_components) {
    auto& registry = load_plugins(plugins, true);
    for (const auto& c : registry.components()) {
      fmt::print("\n### `{}` ({}) - {}\n\n", c.name, c.periodic ? "periodic" : "free-running", c.summary);
      fmt::print("{}", c.schema->empty() ? std::string("No parameters.\n") : compage::markdown_table(*c.schema));
    }
  }
  return exit_ok;
}

struct CommandOptions {
  std::string file;
  std::vector<std::string> overrides;
  std::string log_level;
  std::string duration;
  std::string host;   // --host: the part of a multi-host system to run
  bool join = false;  // run --join: meet a run of the same system already on this host
};

// What the command line asks of a run (and of every command that loads the .ini).
compage::RunOptions run_options(const PluginOptions& plugins, const CommandOptions& options) {
  compage::RunOptions out;
  out.file = options.file;
  if (!options.log_level.empty()) out.overrides.push_back("system.log_level=" + options.log_level);
  if (!options.duration.empty()) out.overrides.push_back("system.duration=" + options.duration);
  out.overrides.insert(out.overrides.end(), options.overrides.begin(), options.overrides.end());
  out.plugin_paths.assign(plugins.paths.begin(), plugins.paths.end());
  out.host = options.host;
  out.join = options.join;
  return out;
}

compage::SystemConfig load(const PluginOptions& plugins, const CommandOptions& options) {
  return compage::load_system(run_options(plugins, options));
}

int command_validate(const PluginOptions& plugins, const CommandOptions& options) {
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
      for (const auto& [host, t] : topic.host_transports)
        parts.push_back(fmt::format("{} on {}", icom::to_string(t), host));
      transport = fmt::format("{}{}", fmt::join(parts, ", "), topic.bridge_dds ? " (bridged to dds)" : "");
    }
    fmt::print("  topic {:<30} {:<9} {:<8} depth {} {}{}\n", topic.name,
               icom::to_string(topic.options.pattern), transport, topic.options.depth,
               icom::to_string(topic.options.policy), topic.external ? ", external" : "");
  }
  return exit_ok;
}

// `compage graph`: the system as Graphviz DOT (stdout or -o), and/or as SVG through `dot`.
int command_graph(const PluginOptions& plugins, const CommandOptions& options, const std::string& dot_file,
                  const std::string& svg_file) {
  const compage::SystemConfig config = load(plugins, options);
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
  if (!svg_file.empty()) compage::cli::render_svg(dot, svg_file);  // DotNotFound is a compage::Error
  return exit_ok;
}

int command_run(const PluginOptions& plugins, const CommandOptions& options) {
  const auto run = run_options(plugins, options);
  return compage::run(compage::load_system(run), run);
}

struct StatusOptions {
  bool json = false;
  double watch = -1;  // seconds between refreshes; < 0: once
  std::string timeout;  // empty: 1 s, or 3 s with hosts (DDS discovery comes first)
};

// --timeout TEXT of `compage status`, or its default: 1 s, 3 s with hosts (DDS discovery first).
std::chrono::milliseconds status_timeout(const std::string& text, const compage::SystemConfig& config) {
  const std::string given = !text.empty() ? text : (config.hosts.size() > 1 ? "3s" : "1s");
  std::chrono::milliseconds timeout{};
  try {
    timeout = std::chrono::duration_cast<std::chrono::milliseconds>(icom::parse_duration(given));
  } catch (const icom::Error& e) {
    throw compage::Error(fmt::format("--timeout {}: {}", text, e.what()));
  }
  if (timeout.count() <= 0) throw compage::Error(fmt::format("--timeout {}: must be longer than 0", text));
  return timeout;
}

// `compage status FILE`: asks every process of the running system (on every host) for its
// status and shows it, once or refreshing.
int command_status(const PluginOptions& plugins, const CommandOptions& options, const StatusOptions& status) {
  std::mutex mutex;
  std::condition_variable cv;
  bool stop = false;
  compage::runtime::SignalWaiter signals([&](int) {
    const std::scoped_lock lock(mutex);
    stop = true;
    cv.notify_all();
  });
  const compage::SystemConfig config = load(plugins, options);
  const auto timeout = status_timeout(status.timeout, config);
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"compage: component manager. Loads components from plugins, configures and runs whole systems "
               "described in one .ini file."};
  app.set_version_flag("--version", std::string("compage ") + "0.1.0 (ABI " + std::to_string(COMPAGE_ABI_VERSION) + ")");
  app.require_subcommand(1);

  PluginOptions plugins;
  CommandOptions options;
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
  run_group->prefix_command();  // its arguments are the launcher's (compage::run_process_group reads them)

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

  // The one error handler: every command throws what it cannot handle, and it is printed
  // here once (exit codes at the top of this file).
  try {
    app.parse(argc, argv);
    if (*run) return command_run(plugins, options);
    if (*run_group) return compage::run_process_group(run_group->remaining());
    if (*validate) return command_validate(plugins, options);
    if (*status) {
      if (status->count("--watch") > 0 && status_options.watch < 0) status_options.watch = 1;
      return command_status(plugins, options, status_options);
    }
    if (*graph) return command_graph(plugins, options, graph_dot_file, graph_svg_file);
    if (*list) return command_list(plugins);
    if (*config) return command_config(plugins, component);
    if (*reference) return command_reference(plugins, with_components);
  } catch (const CLI::ParseError& e) {  // --help and --version too (exit code 0)
    const int code = app.exit(e);
    return e.get_exit_code() == 0 ? code : exit_bad_input;
  } catch (const compage::Error& e) {
    print_error(e.what());
    return exit_bad_input;
  } catch (const std::exception& e) {
    print_error(e.what());
    return exit_runtime_failure;
  }
  return exit_bad_input;
}
