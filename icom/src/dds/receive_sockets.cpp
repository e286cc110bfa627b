#include "dds/receive_sockets.hpp"

#include <arpa/inet.h>
#include <dirent.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace icom::internal::dds {

std::set<int> udp_sockets() {
  std::set<int> found;
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return found;
  while (const dirent* entry = ::readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(entry->d_name, &end, 10);
    if (end == entry->d_name || *end != '\0' || fd == ::dirfd(dir)) continue;
    struct stat info {};
    if (::fstat(static_cast<int>(fd), &info) != 0 || !S_ISSOCK(info.st_mode)) continue;
    int type = 0, family = 0;
    socklen_t size = sizeof type;
    const int sock = static_cast<int>(fd);
    if (::getsockopt(sock, SOL_SOCKET, SO_TYPE, &type, &size) != 0 || type != SOCK_DGRAM) continue;
    size = sizeof family;
    if (::getsockopt(sock, SOL_SOCKET, SO_DOMAIN, &family, &size) != 0 || family != AF_INET) continue;
    found.insert(sock);
  }
  ::closedir(dir);
  return found;
}

std::string device_of(const std::string& interface) {
  if (interface.find(':') != std::string::npos) return {};
  in_addr address{};
  if (::inet_pton(AF_INET, interface.c_str(), &address) != 1) return interface;
  std::string device;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return device;
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    if (reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr == address.s_addr) {
      device = i->ifa_name;
      break;
    }
  }
  ::freeifaddrs(list);
  return device;
}

void bind_receive_sockets(const std::set<int>& before, const std::string& device, std::uint32_t domain) {
  for (const int fd : udp_sockets()) {
    if (before.count(fd) != 0) continue;
    sockaddr_in bound{};
    socklen_t size = sizeof bound;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &size) != 0 || bound.sin_family != AF_INET ||
        bound.sin_addr.s_addr != htonl(INADDR_ANY) || bound.sin_port == 0)
      continue;
    int reuse = 0;
    size = sizeof reuse;
    if (::getsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &reuse, &size) != 0 || reuse != 0) continue;
    const auto length = static_cast<socklen_t>(device.size());
    if (::setsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, device.c_str(), length) != 0) {
      const int code = errno;
      std::fprintf(stderr,
                   "icom dds: domain %u: could not bind the receive socket on port %u to interface '%s' "
                   "(%s); it receives from every interface\n",
                   domain, ntohs(bound.sin_port), device.c_str(), std::strerror(code));
    }
  }
}

}  // namespace icom::internal::dds
