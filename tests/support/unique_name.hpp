#pragma once
// unique_name(): the one helper every test name (system, topic, segment) comes from, so that
// tests never meet, whether they run in one process, side by side under `ctest -j`, or in two
// runs at once: `stem-PID-N-Test`, N a counter of this process (two calls never return the same
// name) and Test the running GTest test (so a leftover segment or a log line says whose it is).
// Outside a test (a peer program, a static initialiser) the last part is left out. The test's
// name is cut so that the whole stays within 40 characters: names end up in places with
// limits (a [topic:NAME] section takes 49, a shm segment name keeps 48 of the system's).

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstddef>
#include <string>

namespace test_support {

inline std::string unique_name(const std::string& stem) {
  static std::atomic<unsigned> counter{0};
  std::string name = stem + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  if (const auto* test = ::testing::UnitTest::GetInstance()->current_test_info()) {
    std::string test_name = test->name();  // "Name" or "Name/param"
    for (char& c : test_name) {
      if (std::isalnum(static_cast<unsigned char>(c)) == 0) c = '_';
    }
    constexpr std::size_t kMaxLength = 40;
    if (name.size() + 1 < kMaxLength) name += "-" + test_name.substr(0, kMaxLength - name.size() - 1);
  }
  return name;
}

}  // namespace test_support
