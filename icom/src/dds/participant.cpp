#include "dds/participant.hpp"

#include <cstdio>

#include "dds/cyclone_domain.hpp"
#include "dds/receive_sockets.hpp"
#include "dds/undecodable.hpp"
#include "dds/wire_format.hpp"
#include "icom/error.hpp"

namespace icom::internal {

std::shared_ptr<DdsParticipant> DdsParticipant::create(const std::string& system,
                                                       const DdsSettings& settings) {
  const std::uint32_t id = dds_domain_id(settings);
  Undecodable::instance().install();
  const std::string config = cyclone_config(settings);
  // A configuration icom generated (not DdsSettings::config) with one interface: its device.
  std::string device;
  if (settings.config.empty() && !config.empty() && settings.interfaces.size() <= 1)
    device = settings.interfaces.empty() ? std::string("lo") : dds::device_of(settings.interfaces.front());
  auto domain = CycloneDomain::get(id, config, device);
  const dds_entity_t participant = dds_create_participant(id, nullptr, nullptr);
  if (participant < 0) {
    throw Error("dds: cannot create a participant in domain " + std::to_string(id) + " (" +
                dds_strretcode(participant) + "); check the interfaces and peers of the DDS configuration");
  }
  return std::make_shared<DdsParticipant>(std::move(domain), participant, system, settings);
}

DdsParticipant::DdsParticipant(std::shared_ptr<CycloneDomain> domain, dds_entity_t participant,
                               std::string system, DdsSettings settings)
    : domain_(std::move(domain)),
      participant_(participant),
      partition_("icom." + system),
      settings_(std::move(settings)),
      recycler_(dds::Recycler::create()) {}

DdsParticipant::~DdsParticipant() {
  dds_delete(participant_);  // frees the samples still held by its readers and writers first
  recycler_->drop();
}

std::uint32_t DdsParticipant::domain_id() const noexcept {
  return domain_->id();
}

std::shared_ptr<std::atomic<std::uint32_t>> DdsParticipant::readers(const std::string& topic) {
  return domain_->readers(topic);
}

DdsParticipant::Topic DdsParticipant::topic(const std::string& name, const dds::WireFormat& format) {
  std::lock_guard lock(mutex_);
  for (const auto& [known, topic] : topics_) {
    if (known == name) return topic;
  }
  const Topic topic = format.create_topic(*this, name);
  if (topic.handle < 0) {
    throw Error("dds: cannot create topic '" + name + "' of type '" + format.type_name() + "' (" +
                dds_strretcode(topic.handle) + ")");
  }
  topics_.emplace_back(name, topic);
  return topic;
}

bool DdsParticipant::next_log() noexcept {
  const auto n = logged_.fetch_add(1, std::memory_order_relaxed);
  return n < 20 || n % 1000 == 0;
}

void DdsParticipant::log(const std::string& message) noexcept {
  if (next_log()) emit(message);
}

void DdsParticipant::emit(const std::string& message) noexcept {
  try {
    if (settings_.log)
      settings_.log(message);
    else
      std::fprintf(stderr, "icom dds: %s\n", message.c_str());
  } catch (...) {
  }
}

}  // namespace icom::internal
