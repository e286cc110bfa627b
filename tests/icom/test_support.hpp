#pragma once
// Helpers shared by the icom tests: unique names, so tests run in parallel without meeting.

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>

#include "icom/icom.hpp"

namespace icom_test {

// A system name no other test (or test process) uses.
inline std::string unique_system(const std::string& label) {
  static std::atomic<int> counter{0};
  return "t" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1)) + "-" + label;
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
