#pragma once
// InprocTransport: topics between threads of one process. The channel lives on the heap
// and is found through the Domain's registry; a sample is a reference to its slot.
//
// A generated type with strings or sequences (idl::Variable) is not serialised here: its
// loan constructs the object in the slot and readers read that object (internal/type_ops.hpp).
// The slot keeps it after the readers are done, until it is loaned again (the transport
// destroys it then, in the loaning thread, which owns the slot) or the topic goes.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "channel/memory.hpp"
#include "channel/transport.hpp"

namespace icom::internal {

// The heap block of an in-process topic and, for lanes of a variable generated type, the
// object each slot holds (null: none yet). Only the slot's owner (the endpoint holding its
// loan) touches its entry; the channel's hand-over of slots orders successive owners.
class InprocMemory final : public ChannelMemory {
 public:
  InprocMemory(std::size_t size, const TopicSpec& spec, std::uint32_t slot_count);
  ~InprocMemory() override;
  // The slot (lane, index) is loaned: destroys the object it held and records that it holds
  // one now, at `data` (the loan constructs it).
  void occupy(std::uint32_t lane, std::uint32_t index, std::byte* data) noexcept;
  bool holds_objects(std::uint32_t lane) const noexcept { return ops_[lane] != nullptr; }

 private:
  HeapMemory heap_;
  const TypeOps* ops_[2] = {nullptr, nullptr};
  std::vector<std::byte*> objects_[2];
};

// The in-process topics of one Domain, by name. Entries expire with their last endpoint.
struct InprocRegistry {
  std::mutex mutex;
  std::map<std::string, std::weak_ptr<InprocMemory>, std::less<>> topics;
};

class __attribute__((visibility("hidden"))) InprocTransport final : public ChannelTransport {
 public:
  // Attaches to the topic, creating it if it is new. @throws Error on a mismatch.
  static std::shared_ptr<InprocTransport> open(InprocRegistry& registry, const TopicOptions& options,
                                               Pattern pattern, Role role, const TopicSpec& spec);
  InprocTransport(std::shared_ptr<InprocMemory> memory, TopicOptions options, std::uint32_t participant)
      : ChannelTransport(memory, std::move(options), participant, false, "in-process channel"),
        objects_(std::move(memory)) {}

  Result<SlotView> loan(Lane lane, std::size_t size) noexcept override;

 private:
  std::shared_ptr<InprocMemory> objects_;
};

}  // namespace icom::internal
