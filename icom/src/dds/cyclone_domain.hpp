#pragma once
// Cyclone domains: one per domain id and process.

#include <dds/dds.h>

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace icom::internal {

// A Cyclone domain created with our configuration (or implicitly, from $CYCLONEDDS_URI);
// shared by the icom Domains of this process that use the same id. Thread-safe.
class CycloneDomain {
 public:
  CycloneDomain(std::uint32_t id, dds_entity_t handle, std::string config)
      : id_(id), handle_(handle), config_(std::move(config)) {}
  ~CycloneDomain();
  CycloneDomain(const CycloneDomain&) = delete;
  CycloneDomain& operator=(const CycloneDomain&) = delete;
  std::uint32_t id() const noexcept { return id_; }
  const std::string& config() const noexcept { return config_; }

  // The domain `id` of this process, created with `config` if it is not alive.
  // `device`: the one interface of a configuration icom generated, whose device the unicast
  // receive sockets are bound to (dds/receive_sockets.hpp); empty: left as Cyclone makes them.
  // @throws Error when the domain is alive with another configuration or cannot be created.
  static std::shared_ptr<CycloneDomain> get(std::uint32_t id, const std::string& config,
                                            const std::string& device);

  // The number of icom readers of DDS topic `name` in this domain and process: those share
  // each received sample (one serdata, one sertype per domain), so a reader may take a
  // sample's memory for its slot only while it is the only one (DdsTransport::decode_into).
  std::shared_ptr<std::atomic<std::uint32_t>> readers(const std::string& name);

 private:
  std::uint32_t id_;
  dds_entity_t handle_;
  std::string config_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<std::atomic<std::uint32_t>>> readers_;
};

}  // namespace icom::internal
