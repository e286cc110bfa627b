#include "shm_transport.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "icom/error.hpp"
#include "shm_segment.hpp"

namespace icom::internal {
namespace {

std::string sanitise(std::string_view text, std::size_t limit) {
  std::string out;
  for (const char c : text.substr(0, limit)) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    out += plain ? c : '_';
  }
  return out;
}

}  // namespace

std::string ShmTransport::segment_name(std::string_view system, std::string_view topic) {
  std::string key(system);
  key += '\0';
  key += topic;
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(fnv1a(key.data(), key.size())));
  return "/icom." + std::to_string(::geteuid()) + "." + sanitise(system, 48) + "." + sanitise(topic, 96) + "." + hash;
}

std::shared_ptr<ShmTransport> ShmTransport::open(std::string_view system, const TopicOptions& options,
                                                 Pattern pattern, Role role, const TopicSpec& spec) {
  const Geometry geometry = Channel::geometry_for(options, pattern, spec);
  const std::string name = segment_name(system, options.name);
  // Each pass either joins or sees the segment being replaced; a few passes settle any race.
  for (int attempt = 0; attempt < 500; ++attempt) {
    if (auto created = ShmSegment::create(name, geometry.total_size, options.name)) {
      const std::uint32_t participant = Channel::initialise(created->base(), geometry, spec, role, true);
      Channel::publish_ready(created->base());
      return std::make_shared<ShmTransport>(created, options, participant);
    }
    ShmSegment::OpenStatus status{};
    auto segment = ShmSegment::open(name, options.name, status);
    if (!segment) continue;  // vanished or stale (removed): create it
    Channel channel(segment->base(), segment->size(), options.name, "shared-memory segment '" + name + "'", true);
    std::uint32_t participant = 0;
    switch (channel.attach(geometry, spec, role, participant)) {
      case Channel::AttachOutcome::joined:
        return std::make_shared<ShmTransport>(segment, options, participant);
      case Channel::AttachOutcome::abandoned:
        segment->unlink();  // left by a run that died: replace it
        break;
      case Channel::AttachOutcome::retry:
        std::this_thread::sleep_for(std::chrono::microseconds(200));  // its last user is unlinking it
        break;
    }
  }
  throw Error("topic '" + options.name + "': cannot attach to shared-memory segment '" + name + "'");
}

}  // namespace icom::internal
