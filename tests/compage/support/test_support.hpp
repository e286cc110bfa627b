#pragma once
// Helpers shared by the compage test programs: a unique temporary directory per test, file
// helpers, loading the test plugins, and reading the event files the test plugins write.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "compage/error.hpp"
#include "compage/registry.hpp"
#include "dds_domain.hpp"
#include "unique_name.hpp"

extern char** environ;

namespace compage_test {

namespace fs = std::filesystem;

/// A directory of its own (mkdtemp), removed with everything in it when the test ends.
class TempDir {
 public:
  TempDir() {
    const fs::path base = [] {
      const char* tmp = std::getenv("TMPDIR");
      return fs::path(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp");
    }();
    std::string pattern = (base / "compage-test-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const fs::path& path() const noexcept { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

  /// Writes `content` to `name` in this directory and returns its path.
  fs::path write(const std::string& name, const std::string& content) const {
    const fs::path file = path_ / name;
    std::ofstream out(file, std::ios::binary);
    out << content;
    return file;
  }

 private:
  fs::path path_;
};

inline std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

inline std::vector<std::string> read_lines(const fs::path& file) {
  std::vector<std::string> lines;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

/// Lines of an event file whose first word is `event` ("construct", "destruct", ...), as
/// the second word (the instance name), in file order.
inline std::vector<std::string> events_named(const fs::path& file, const std::string& event) {
  std::vector<std::string> out;
  for (const auto& line : read_lines(file)) {
    std::istringstream words(line);
    std::string first, second;
    words >> first >> second;
    if (first == event) out.push_back(second);
  }
  return out;
}

/// The value of `key=` in the event line `event instance ...`, or "".
inline std::string event_field(const fs::path& file, const std::string& event, const std::string& instance,
                               const std::string& key) {
  for (const auto& line : read_lines(file)) {
    std::istringstream words(line);
    std::string first, second, word;
    words >> first >> second;
    if (first != event || second != instance) continue;
    while (words >> word) {
      if (word.rfind(key + "=", 0) == 0) return word.substr(key.size() + 1);
    }
  }
  return "";
}

/// Polls `condition` every 5 ms until it holds or `timeout` passes.
template <class Condition>
bool eventually(Condition condition, std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

/// Loads the good test plugins into the process-wide registry (idempotent).
inline compage::ComponentRegistry& registry_with_test_plugins() {
  auto& registry = compage::ComponentRegistry::global();
  registry.load(COMPAGE_TEST_GOOD_PLUGIN);
  registry.load(COMPAGE_TEST_MORE_PLUGIN);
  return registry;
}

/// Text of a .ini value that is safe to embed: a path in double quotes.
inline std::string quoted(const fs::path& path) { return "\"" + path.string() + "\""; }

/// The message of the compage::Error that `action` throws; a test failure if it throws none.
template <class Action>
std::string error_message(Action action) {
  try {
    action();
  } catch (const compage::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a compage::Error, none was thrown";
  return "<no compage::Error>";
}

/// Starts `args[0]` with `args` (no shell), stdout and stderr to `log`; the pid, or -1.
inline pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

/// `stem-PID-N-Test` (tests/support/unique_name.hpp): names (systems, topics) no other test
/// shares; each call gives a new one, so a test keeps the name it uses twice.
inline std::string unique(const std::string& stem) {
  return test_support::unique_name(stem);
}

/// The Cyclone domain id this test process holds (tests/support/dds_domain.hpp).
inline int dds_domain_id() {
  return test_support::dds_domain_id();
}

/// Its exit code (128 + signal when killed); -1, after killing it, when `timeout` passes.
inline int wait_exit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace compage_test

