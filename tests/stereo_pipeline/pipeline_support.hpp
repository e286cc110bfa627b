#pragma once
// Helpers of the stereo pipeline tests: a temporary directory per test, the stereo plugin
// loaded once, systems from .ini text, running programs.

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "compage/config.hpp"
#include "compage/registry.hpp"
#include "compage/system.hpp"
#include "unique_name.hpp"

namespace stereo_test {

namespace fs = std::filesystem;

/// A directory of its own (mkdtemp), removed with its contents at the end of the test.
class TempDir {
 public:
  TempDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = (fs::path(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") / "stereo-test-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }
  fs::path write(const std::string& name, const std::string& content) const {
    std::ofstream(path_ / name, std::ios::binary) << content;
    return path_ / name;
  }

 private:
  fs::path path_;
};

inline compage::ComponentRegistry& registry() {
  static compage::ComponentRegistry& r = [] () -> compage::ComponentRegistry& {
    auto& g = compage::ComponentRegistry::global();
    g.load(STEREO_PLUGIN);
    return g;
  }();
  return r;
}

/// Replaces every @DIR@ with `dir`.
inline std::string with_dir(std::string text, const fs::path& dir) {
  const std::string key = "@DIR@";
  for (auto at = text.find(key); at != std::string::npos; at = text.find(key)) text.replace(at, key.size(), dir.string());
  return text;
}

inline compage::SystemConfig config(const std::string& text) {
  return compage::parse_system_config(text, "test.ini", registry());
}

/// A system with its log captured.
struct LoggedSystem {
  std::ostringstream text;
  std::unique_ptr<compage::System> system;
  explicit LoggedSystem(compage::SystemConfig cfg)
      : system(std::make_unique<compage::System>(std::move(cfg), std::make_shared<spdlog::sinks::ostream_sink_mt>(text))) {}
  std::string log() const { return text.str(); }
};

/// Runs `command` through the shell; returns its exit status and stdout+stderr.
inline std::pair<int, std::string> run(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed"};
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe) != nullptr) out += buffer.data();
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

/// The common topic sections of a test pipeline (frames -> disparity -> results).
inline std::string topics(const std::string& frames_payload = "4MiB", const std::string& result_payload = "4MiB") {
  return "[topic:t/frames]\npolicy = block\nmax_payload = " + frames_payload +
         "\nblock_timeout = 5s\n"
         "[topic:t/disparity]\npolicy = block\nmax_held = 8\nmax_payload = " + result_payload +
         "\nblock_timeout = 5s\n"
         "[topic:t/results]\nmax_payload = " + result_payload + "\n";
}

}  // namespace stereo_test
