#pragma once
// DdsParticipant: the Cyclone participant of one icom Domain.

#include <dds/dds.h>
#include <dds/ddsi/ddsi_sertype.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "dds/recycler.hpp"
#include "icom/topic_options.hpp"

namespace icom::internal {

class CycloneDomain;
namespace dds {
class WireFormat;
}

// One Cyclone participant for one icom Domain; endpoints keep it alive. Thread-safe.
class DdsParticipant {
 public:
  // @throws Error when Cyclone cannot start (bad configuration, no such interface).
  static std::shared_ptr<DdsParticipant> create(const std::string& system, const DdsSettings& settings);
  DdsParticipant(std::shared_ptr<CycloneDomain> domain, dds_entity_t participant, std::string system,
                 DdsSettings settings);
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  dds_entity_t handle() const noexcept { return participant_; }
  const std::string& partition() const noexcept { return partition_; }
  const DdsSettings& settings() const noexcept { return settings_; }
  std::uint32_t domain_id() const noexcept;
  // The topic of this participant with that name, of the type of `format` (created once, by
  // the format: dds/wire_format.hpp).
  // @throws Error when Cyclone refuses the topic.
  struct Topic {
    dds_entity_t handle = 0;
    const ddsi_sertype* sertype = nullptr;  // the format's own sertype; nullptr: Cyclone's
  };
  Topic topic(const std::string& name, const dds::WireFormat& format);
  // Blocks for slots and serialised samples (shared with the envelope sertype's serdatas).
  dds::Recycler& recycler() const noexcept { return *recycler_; }
  // The count of icom readers of that DDS topic in this process and domain (see decode_into).
  std::shared_ptr<std::atomic<std::uint32_t>> readers(const std::string& topic);
  // Logs an error about received data (rate-limited: the first 20, then every 1000th).
  void log(const std::string& message) noexcept;
  // The same in two steps, for a message that costs something to make: whether the next one
  // is printed (counts it), then printing it.
  bool next_log() noexcept;
  void emit(const std::string& message) noexcept;

 private:
  std::shared_ptr<CycloneDomain> domain_;
  dds_entity_t participant_;
  std::string partition_;
  DdsSettings settings_;
  dds::Recycler* recycler_;  // counted reference
  std::mutex mutex_;
  std::vector<std::pair<std::string, Topic>> topics_;
  std::atomic<std::uint64_t> logged_{0};
};

}  // namespace icom::internal
