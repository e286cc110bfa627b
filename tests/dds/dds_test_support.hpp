#pragma once
// Shared by the DDS tests: a Cyclone domain id of their own (test_support::dds_domain_id(), so
// test processes running in parallel never see each other) and unique system names.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include <icom/icom.hpp>

#include "dds_domain.hpp"
#include "unique_name.hpp"

namespace dds_test {

using namespace std::chrono_literals;

// Held by this process (see dds_domain.hpp); the test's children get it on their command line.
inline int domain_id() {
  return test_support::dds_domain_id();
}

inline icom::DdsSettings settings(int domain = domain_id()) {
  icom::DdsSettings s;
  s.domain_id = domain;
  return s;
}

inline std::string unique(const std::string& base) {
  return test_support::unique_name(base);
}

inline icom::TopicOptions topic(const std::string& name) {
  icom::TopicOptions options;
  options.name = name;
  options.transport = icom::Transport::dds;
  return options;
}

// Waits until `done()` or `timeout`.
template <class Done>
bool eventually(Done&& done, std::chrono::milliseconds timeout = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(2ms);
  }
  return done();
}

// A Domain whose topics default to DDS, on this test process's domain id.
inline icom::Domain make_domain(const std::string& system) {
  return icom::Domain(system, icom::Transport::dds, settings());
}

// n bytes of a pattern that differs per seed, to check payloads arrive byte for byte.
inline std::vector<std::byte> pattern_bytes(std::size_t n, std::uint8_t seed) {
  std::vector<std::byte> bytes(n);
  for (std::size_t i = 0; i < n; ++i) bytes[i] = static_cast<std::byte>((i * 131 + seed) & 0xff);
  return bytes;
}

}  // namespace dds_test
