#pragma once
// DdsRouter: which matched reader a routed writer (PUSH-PULL, REQ-REP) addresses.

#include <dds/dds.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "icom/internal/topic_transport.hpp"

namespace icom::internal {

// The matched readers of one writer that may be given work: icom readers of the wanted kind
// and type, matched for at least `grace` (see docs/icom.md, PUSH-PULL over DDS). Readers say
// who they are in their USER_DATA QoS: "icom:<kind>:<id>:<type id>" (hex). Used by the
// writer's one thread.
class DdsRouter {
 public:
  DdsRouter() = default;
  DdsRouter(dds_entity_t writer, std::string kind, std::uint64_t type_id, Clock::duration grace)
      : writer_(writer), kind_(std::move(kind)), type_id_(type_id), grace_(grace) {}
  // The next eligible reader's id in round-robin order; 0 if none.
  std::uint64_t pick() noexcept;
  // Whether reader `id` is matched and eligible.
  bool has(std::uint64_t id) noexcept;
  // How many matched readers are eligible now.
  std::size_t eligible() noexcept;

 private:
  struct Peer {
    dds_instance_handle_t handle;
    std::uint64_t id;  // 0: not an icom reader of our kind and type
    Clock::time_point since;
  };
  void refresh() noexcept;
  dds_entity_t writer_ = 0;
  std::string kind_;
  std::uint64_t type_id_ = 0;
  Clock::duration grace_{};
  std::vector<Peer> peers_;
  std::vector<dds_instance_handle_t> handles_;
  std::uint32_t total_ = 0;
  std::size_t next_ = 0;
};

}  // namespace icom::internal
