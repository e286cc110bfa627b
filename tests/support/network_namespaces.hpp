#pragma once
// NamespacePair: two "hosts" for multi-machine tests: network namespaces joined by a veth pair,
// with addresses that exist only inside them (10.<net>.<pid-derived>.1 and .2), loopback up in
// each. Traffic never leaves the pair. Needs root (`ip netns add`); the destructor kills what
// still runs in them and removes both (which removes the veth pair too), also after a failed
// assertion.

#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

namespace test_support {

class NamespacePair {
 public:
  /// `tag` keeps the names of two test programs running at once apart; `net` is the second
  /// octet of the addresses.
  NamespacePair(const std::string& tag, int net) {
    const std::string pid = std::to_string(::getpid());
    const std::string short_pid = pid.substr(pid.size() > 8 ? pid.size() - 8 : 0);
    ns_[0] = tag + "-a-" + pid;
    ns_[1] = tag + "-b-" + pid;
    veth_[0] = tag.substr(0, 4) + "a" + short_pid;  // interface names: at most 15 characters
    veth_[1] = tag.substr(0, 4) + "b" + short_pid;
    const int subnet = 1 + static_cast<int>(::getpid() % 250);
    address_[0] = "10." + std::to_string(net) + "." + std::to_string(subnet) + ".1";
    address_[1] = "10." + std::to_string(net) + "." + std::to_string(subnet) + ".2";
    ok_ = run("ip netns add " + ns_[0]) && run("ip netns add " + ns_[1]) &&
          run("ip link add " + veth_[0] + " netns " + ns_[0] + " type veth peer name " + veth_[1] + " netns " + ns_[1]);
    for (int i = 0; ok_ && i < 2; ++i) {
      ok_ = run(exec(i) + "ip addr add " + address_[i] + "/24 dev " + veth_[i]) &&
            run(exec(i) + "ip link set " + veth_[i] + " up") && run(exec(i) + "ip link set lo up");
    }
  }
  ~NamespacePair() {
    for (const auto& ns : ns_) {
      if (!ns.empty()) (void)run("ip netns pids " + ns + " | xargs -r kill -9; ip netns del " + ns, true);
    }
  }
  NamespacePair(const NamespacePair&) = delete;
  NamespacePair& operator=(const NamespacePair&) = delete;

  bool ok() const { return ok_; }
  /// The command prefix that runs a program in host `i` (0 or 1).
  std::vector<std::string> prefix(int i) const { return {"/usr/sbin/ip", "netns", "exec", ns_[i]}; }
  const std::string& address(int i) const { return address_[i]; }
  const std::string& interface(int i) const { return veth_[i]; }

 private:
  std::string exec(int i) const { return "ip netns exec " + ns_[i] + " "; }
  static bool run(const std::string& command, bool quiet = false) {
    return std::system((command + (quiet ? " >/dev/null 2>&1" : "")).c_str()) == 0;
  }
  std::string ns_[2], veth_[2], address_[2];
  bool ok_ = false;
};

}  // namespace test_support
