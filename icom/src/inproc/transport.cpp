#include "inproc/transport.hpp"

#include "icom/error.hpp"
#include "icom/internal/type_ops.hpp"

namespace icom::internal {

InprocMemory::InprocMemory(std::size_t size, const TopicSpec& spec, std::uint32_t slot_count) : heap_(size) {
  base_ = heap_.base();
  size_ = heap_.size();
  for (std::uint32_t lane = 0; lane < 2; ++lane) {
    const TypeOps* ops = spec.ops[lane];
    if (ops == nullptr || ops->fixed) continue;
    ops_[lane] = ops;
    objects_[lane].assign(slot_count, nullptr);
  }
}

InprocMemory::~InprocMemory() {
  for (std::uint32_t lane = 0; lane < 2; ++lane)
    for (std::byte* object : objects_[lane])
      if (object != nullptr) ops_[lane]->destroy(object);
}

void InprocMemory::occupy(std::uint32_t lane, std::uint32_t index, std::byte* data) noexcept {
  std::byte*& object = objects_[lane][index];
  if (object != nullptr) ops_[lane]->destroy(object);
  object = data;
}

Result<SlotView> InprocTransport::loan(Lane lane, std::size_t size) noexcept {
  auto slot = ChannelTransport::loan(lane, size);
  const auto index = static_cast<std::uint32_t>(lane);
  if (slot && objects_->holds_objects(index)) objects_->occupy(index, slot->index, slot->data);
  return slot;
}

std::shared_ptr<InprocTransport> InprocTransport::open(InprocRegistry& registry, const TopicOptions& options,
                                                       Pattern pattern, Role role, const TopicSpec& spec) {
  const Geometry geometry = Channel::geometry_for(options, pattern, spec);
  std::lock_guard lock(registry.mutex);
  // A second pass only happens when the topic's last endpoint is leaving right now.
  for (int attempt = 0; attempt < 2; ++attempt) {
    std::shared_ptr<InprocMemory> memory = registry.topics[options.name].lock();
    if (!memory) {
      memory = std::make_shared<InprocMemory>(geometry.total_size, spec, geometry.slot_count);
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
