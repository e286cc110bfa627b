#include "shm/transport.hpp"

#include <unistd.h>

#include <chrono>
#include <optional>
#include <thread>

#include "icom/error.hpp"
#include "shm/directory.hpp"
#include "shm/segment.hpp"

namespace icom::internal {

std::string ShmTransport::segment_name(std::string_view system, std::string_view topic) {
  return segment_file_name(system, topic);
}

std::shared_ptr<ShmTransport> ShmTransport::open(std::string_view system, const TopicOptions& options,
                                                 Pattern pattern, Role role, const TopicSpec& spec) {
  const Geometry geometry = Channel::geometry_for(options, pattern, spec);
  const std::string name = segment_name(system, options.name);
  // Each pass either joins or sees the segment being replaced; a few passes settle any race.
  for (int attempt = 0; attempt < 500; ++attempt) {
    if (auto created = ShmSegment::create(name, geometry.total_size, options.name)) {
      const std::uint32_t participant = Channel::initialise(created->base(), geometry, spec, role);
      Channel::publish_ready(created->base());
      return std::make_shared<ShmTransport>(created, options, participant);
    }
    ShmSegment::OpenStatus status{};
    auto segment = ShmSegment::open(name, options.name, status);
    if (!segment) {  // vanished, or stale (removed): create it; busy: being replaced
      if (status == ShmSegment::OpenStatus::busy) std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    const std::string what = "shared-memory segment '" + segment->path() + "'";
    std::optional<Channel> channel;
    try {
      channel.emplace(segment->base(), segment->size(), options.name, what, true);
    } catch (const Error& error) {
      // A corrupt (or foreign-layout) header: replaced when no live process uses it.
      if (segment->sole_user()) {
        segment->unlink();
        continue;
      }
      throw Error(std::string(error.what()) + "; it is still in use: " + ShmSegment::removal_hint(name));
    }
    std::uint32_t participant = 0;
    switch (channel->attach(geometry, spec, role, participant)) {
      case Channel::AttachOutcome::joined:
        return std::make_shared<ShmTransport>(segment, options, participant);
      case Channel::AttachOutcome::abandoned:
        segment->unlink();  // left by a run that died: replace it
        break;
      case Channel::AttachOutcome::retry:
        std::this_thread::sleep_for(std::chrono::microseconds(200));  // its last user is unlinking it
        break;
      case Channel::AttachOutcome::unlockable:
        if (segment->sole_user()) {
          segment->unlink();  // nobody alive uses it: whatever holds its lock is dead
          break;
        }
        throw Error("topic '" + options.name + "': cannot lock " + what +
                    ": held for over 2 s by a live thread (a stopped process) or scribbled over; " +
                    ShmSegment::removal_hint(name));
    }
  }
  throw Error("topic '" + options.name + "': cannot attach to shared-memory segment '" + name + "'");
}

}  // namespace icom::internal
