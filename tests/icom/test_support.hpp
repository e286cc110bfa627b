#pragma once
// Helpers shared by the icom tests: unique names, so tests run in parallel without meeting.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "icom/icom.hpp"
#include "unique_name.hpp"

namespace icom_test {

// A system name no other test (or test process) uses.
inline std::string unique_system(const std::string& label) {
  return test_support::unique_name("t-" + label);
}

// Polls `done()` every 2 ms until it holds or `timeout` passes; the result of a last look.
template <class Done>
bool eventually(Done&& done, std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

// True while the topic's segment exists (in icom::shm_directory()).
inline bool segment_exists(const icom::Domain& domain, const std::string& topic) {
  return std::filesystem::exists(domain.segment_name(topic));
}

struct Pose {
  double x = 0, y = 0, z = 0;
  std::uint64_t id = 0;
};

struct Query {
  std::uint64_t value = 0;
  std::uint64_t client = 0;
};

struct Answer {
  std::uint64_t value = 0;
  std::uint64_t client = 0;
};

}  // namespace icom_test

ICOM_MESSAGE(icom_test::Pose, "icom_test::Pose");
ICOM_MESSAGE(icom_test::Query, "icom_test::Query");
ICOM_MESSAGE(icom_test::Answer, "icom_test::Answer");
