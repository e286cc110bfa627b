#include "dds/cyclone_domain.hpp"

#include <set>

#include "dds/receive_sockets.hpp"
#include "icom/error.hpp"

namespace icom::internal {

CycloneDomain::~CycloneDomain() {
  if (handle_ > 0) dds_delete(handle_);
}

std::shared_ptr<CycloneDomain> CycloneDomain::get(std::uint32_t id, const std::string& config,
                                                  const std::string& device) {
  static std::mutex mutex;
  static std::map<std::uint32_t, std::weak_ptr<CycloneDomain>> domains;
  std::lock_guard lock(mutex);
  if (auto alive = domains[id].lock()) {
    if (alive->config() != config) {
      throw Error(
          "dds: domain " + std::to_string(id) +
          " is already in use in this process with another configuration (one configuration per domain id "
          "and process)");
    }
    return alive;
  }
  dds_entity_t handle = 0;
  if (!config.empty()) {
    const std::set<int> before = device.empty() ? std::set<int>{} : dds::udp_sockets();
    handle = dds_create_domain(id, config.c_str());
    if (handle < 0) {
      throw Error("dds: cannot create Cyclone domain " + std::to_string(id) + " (" + dds_strretcode(handle) +
                  "); configuration: " + config);
    }
    if (!device.empty()) dds::bind_receive_sockets(before, device, id);
  }
  auto created = std::make_shared<CycloneDomain>(id, handle, config);
  domains[id] = created;
  return created;
}

std::shared_ptr<std::atomic<std::uint32_t>> CycloneDomain::readers(const std::string& name) {
  std::lock_guard lock(mutex_);
  auto& count = readers_[name];
  if (!count) count = std::make_shared<std::atomic<std::uint32_t>>(0);
  return count;
}

}  // namespace icom::internal
