#pragma once
// PeerProcess: icom_test_peer started as a child process (see tests/support/child_process.hpp).

#include <string>
#include <utility>
#include <vector>

#include "child_process.hpp"

namespace icom_test {

class PeerProcess : public test_support::ChildProcess {
 public:
  explicit PeerProcess(std::vector<std::string> args) : ChildProcess(with_peer(std::move(args))) {}

 private:
  static std::vector<std::string> with_peer(std::vector<std::string> args) {
    args.insert(args.begin(), ICOM_TEST_PEER);
    return args;
  }
};

}  // namespace icom_test
