#pragma once
// PeerProcess: dds_test_peer (or, with `raw`, any program) started as a child process (see
// tests/support/child_process.hpp).

#include <string>
#include <utility>
#include <vector>

#include "child_process.hpp"

namespace dds_test {

class PeerProcess : public test_support::ChildProcess {
 public:
  explicit PeerProcess(std::vector<std::string> args, bool raw = false)
      : ChildProcess(raw ? std::move(args) : with_peer(std::move(args))) {}

 private:
  static std::vector<std::string> with_peer(std::vector<std::string> args) {
    args.insert(args.begin(), DDS_TEST_PEER);
    return args;
  }
};

}  // namespace dds_test
