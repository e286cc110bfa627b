#pragma once
// dds_domain_id(): the Cyclone domain id of this test process, used by every test that speaks
// DDS (tests/dds, the compage tests with a [dds] section, ros2_interop_test.py) and passed to
// the processes it starts.
//
// Ids come from 1 ... 232 (232 is Cyclone's limit for the port mapping; 0, the default domain,
// is left to other software). A process claims its id by binding the abstract Unix socket
// "icom-test-dds-domain-ID" and keeps it until it exits (the kernel frees it then, also after
// a crash, and leaves no file). An id another process holds is skipped, so no two test
// processes alive at the same time on this machine (one run or several, the Python test
// included) share a domain; the search starts at a point derived from the pid, so it usually
// takes one try. Only when all 232 are held does it fall back to the pid-derived id.
// Processes inside a network namespace of their own see other abstract sockets; they get
// their id on the command line from the test that holds it.

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstring>
#include <string>

namespace test_support {

inline constexpr int dds_first_domain = 1;
inline constexpr int dds_domain_count = 232;

// Claims a free id (see above); each call claims another one.
inline int claim_dds_domain_id() {
  const int start = static_cast<int>(::getpid() % dds_domain_count);
  for (int i = 0; i < dds_domain_count; ++i) {
    const int id = dds_first_domain + (start + i) % dds_domain_count;
    const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) break;
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    const std::string name = "icom-test-dds-domain-" + std::to_string(id);
    std::memcpy(address.sun_path + 1, name.data(), name.size());  // sun_path[0] == 0: abstract
    const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), length) == 0) return id;  // fd kept open
    ::close(fd);
  }
  return dds_first_domain + start;
}

// This process's domain id: claimed on the first call, the same afterwards.
inline int dds_domain_id() {
  static const int id = claim_dds_domain_id();
  return id;
}

}  // namespace test_support
