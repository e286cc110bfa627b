#include "inproc/transport.hpp"

#include "icom/error.hpp"

namespace icom::internal {

std::shared_ptr<InprocTransport> InprocTransport::open(InprocRegistry& registry, const TopicOptions& options,
                                                       Pattern pattern, Role role, const TopicSpec& spec) {
  const Geometry geometry = Channel::geometry_for(options, pattern, spec);
  std::lock_guard lock(registry.mutex);
  // A second pass only happens when the topic's last endpoint is leaving right now.
  for (int attempt = 0; attempt < 2; ++attempt) {
    std::shared_ptr<ChannelMemory> memory = registry.topics[options.name].lock();
    if (!memory) {
      memory = std::make_shared<HeapMemory>(geometry.total_size);
      const std::uint32_t participant = Channel::initialise(memory->base(), geometry, spec, role);
      Channel::publish_ready(memory->base());
      registry.topics[options.name] = memory;
      return std::make_shared<InprocTransport>(memory, options, participant);
    }
    Channel channel(memory->base(), memory->size(), options.name, "in-process channel", false);
    std::uint32_t participant = 0;
    if (channel.attach(geometry, spec, role, participant) == Channel::AttachOutcome::joined) {
      return std::make_shared<InprocTransport>(memory, options, participant);
    }
    registry.topics.erase(options.name);
  }
  throw Error("topic '" + options.name + "': cannot attach to the in-process channel");
}

}  // namespace icom::internal
