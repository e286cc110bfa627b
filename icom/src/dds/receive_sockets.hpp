#pragma once
// Unicast receive sockets on the configured interface only.
//
// Cyclone 0.10 binds its unicast receive sockets to INADDR_ANY whatever the interfaces of the
// configuration (ddsi_udp.c: DDSI_TRAN_QOS_RECV_UC is always bind_to_any; no configuration
// option changes it in 0.10, nor in later releases): with the loopback-only default anyone on
// any network of the host could still send into them. So icom binds those sockets to the
// configured interface's device (SO_BINDTODEVICE, unprivileged since Linux 5.7) once Cyclone
// has made them: a datagram arriving on any other interface is not delivered to them. The
// sockets are the UDP/IPv4 ones that appeared in this process while Cyclone created the domain,
// bound to INADDR_ANY without SO_REUSEADDR (multicast receive sockets have it and stay as they
// are). Only with one interface (a device can be only one) and a configuration icom generated.

#include <cstdint>
#include <set>
#include <string>

namespace icom::internal::dds {

// The IPv4 UDP sockets of this process.
std::set<int> udp_sockets();

// The device of an interface as the configuration names it (a name, or an IPv4 address);
// empty for an IPv6 address or an address of no interface here.
std::string device_of(const std::string& interface);

// Binds the unicast receive sockets among the UDP sockets not in `before` to `device`; an
// error names the socket and the reason.
void bind_receive_sockets(const std::set<int>& before, const std::string& device, std::uint32_t domain);

}  // namespace icom::internal::dds
