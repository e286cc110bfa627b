#include "child_command.hpp"

#include <charconv>
#include <filesystem>
#include <optional>
#include <system_error>

#include <fmt/format.h>

#include "compage/error.hpp"

namespace compage::runtime {
namespace {

constexpr const char* subcommand = "run-group";

template <typename Integer>
Integer parse_integer(const std::string& option, const std::string& text) {
  Integer value{};
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) {
    throw Error(fmt::format("{} {}: {} needs an integer, not '{}'", subcommand, option, option, text));
  }
  return value;
}

// Reads the arguments in order, giving each option its value (the next argument, or the text
// after '=' in `--option=value`).
class ArgumentReader {
 public:
  explicit ArgumentReader(const std::vector<std::string>& arguments) : arguments_(arguments) {}
  bool done() const { return at_ == arguments_.size(); }
  /// The next argument; for `--name=value`, `--name` (value() returns the rest).
  std::string next() {
    std::string argument = arguments_[at_++];
    const auto equals = argument.find('=');
    if (argument.starts_with("--") && equals != std::string::npos) {
      inline_value_ = argument.substr(equals + 1);
      argument.resize(equals);
    }
    return argument;
  }
  std::string value(const std::string& option) {
    if (inline_value_) {
      std::string value = std::move(*inline_value_);
      inline_value_.reset();
      return value;
    }
    if (done()) throw Error(fmt::format("{}: {} needs a value", subcommand, option));
    return arguments_[at_++];
  }
  bool inline_value_pending() const { return inline_value_.has_value(); }

 private:
  const std::vector<std::string>& arguments_;
  std::size_t at_ = 0;
  std::optional<std::string> inline_value_;
};

}  // namespace

std::vector<std::string> ChildCommand::to_argv() const {
  std::vector<std::string> argv{
      executable, subcommand, file, "--group", group, "--parent-pid", std::to_string(parent_pid)};
  if (!host.empty()) argv.insert(argv.end(), {"--host", host});
  for (const auto& path : plugin_paths) argv.insert(argv.end(), {"-P", path});
  for (const auto& override_ : overrides) argv.insert(argv.end(), {"--set", override_});
  if (crash_fd >= 0) argv.insert(argv.end(), {"--crash-fd", std::to_string(crash_fd)});
  return argv;
}

ChildCommand ChildCommand::parse(const std::vector<std::string>& arguments) {
  ChildCommand command;
  bool has_group = false;
  ArgumentReader reader(arguments);
  while (!reader.done()) {
    const std::string option = reader.next();
    if (option == "--group") {
      command.group = reader.value(option);
      has_group = true;
    } else if (option == "--parent-pid") {
      command.parent_pid = parse_integer<pid_t>(option, reader.value(option));
    } else if (option == "--host") {
      command.host = reader.value(option);
    } else if (option == "-P" || option == "--plugin-path") {
      command.plugin_paths.push_back(reader.value(option));
      std::error_code ec;
      if (!std::filesystem::is_directory(command.plugin_paths.back(), ec)) {
        throw Error(fmt::format("{} {}: directory does not exist: {}", subcommand, option,
                                command.plugin_paths.back()));
      }
    } else if (option == "-s" || option == "--set") {
      command.overrides.push_back(reader.value(option));
    } else if (option == "--crash-fd") {
      command.crash_fd = parse_integer<int>(option, reader.value(option));
    } else if (!option.starts_with("-") && command.file.empty() && !reader.inline_value_pending()) {
      command.file = option;
    } else {
      throw Error(fmt::format("{}: unexpected argument '{}'", subcommand, option));
    }
  }
  if (command.file.empty()) throw Error(fmt::format("{}: the system's .ini file is required", subcommand));
  if (!has_group) throw Error(fmt::format("{}: --group is required", subcommand));
  return command;
}

}  // namespace compage::runtime
