// A program of your own that runs a compage system through the public runner
// (compage/runner.hpp), as `compage run` does: plugins, validation, process groups and their
// supervision, signals, the control endpoint. docs/getting-started.md, "Embedding compage".
//
//   compage-embed FILE.ini [-P PLUGIN_DIR]... [--set KEY=VALUE]...
//
// Its process groups run in this same program: the launcher starts it again as
// `compage-embed run-group ...`, which main() hands to compage::run_process_group().

#include <cstdio>
#include <string>
#include <vector>

#include <compage/error.hpp>
#include <compage/runner.hpp>

namespace {

compage::RunOptions parse(const std::vector<std::string>& args) {
  compage::RunOptions options;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const bool has_value = i + 1 < args.size();
    if (args[i] == "-P" && has_value) {
      options.plugin_paths.emplace_back(args[++i]);
    } else if (args[i] == "--set" && has_value) {
      options.overrides.push_back(args[++i]);
    } else if (options.file.empty()) {
      options.file = args[i];
    } else {
      throw compage::Error("unexpected argument '" + args[i] + "'");
    }
  }
  if (options.file.empty())
    throw compage::Error("usage: compage-embed FILE.ini [-P DIR]... [--set KEY=VALUE]...");
  return options;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (!args.empty() && args.front() == "run-group") {
      return compage::run_process_group({args.begin() + 1, args.end()});
    }
    const compage::RunOptions options = parse(args);
    const compage::SystemConfig config = compage::load_system(options);
    std::printf("embed: running system '%s': %zu instances, %zu process groups\n", config.name.c_str(),
                config.instances.size(), config.processes.size());
    std::fflush(stdout);
    const int status = compage::run(config, options);
    std::printf("embed: system '%s' ended with status %d\n", config.name.c_str(), status);
    return status;
  } catch (const compage::Error& e) {
    std::fprintf(stderr, "embed: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embed: error: %s\n", e.what());
    return 1;
  }
}
