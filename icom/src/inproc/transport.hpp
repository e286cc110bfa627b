#pragma once
// InprocTransport: topics between threads of one process. The channel lives on the heap
// and is found through the Domain's registry; a sample is a reference to its slot.

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "channel/transport.hpp"

namespace icom::internal {

// The in-process topics of one Domain, by name. Entries expire with their last endpoint.
struct InprocRegistry {
  std::mutex mutex;
  std::map<std::string, std::weak_ptr<ChannelMemory>, std::less<>> topics;
};

class __attribute__((visibility("hidden"))) InprocTransport final : public ChannelTransport {
 public:
  // Attaches to the topic, creating it if it is new. @throws Error on a mismatch.
  static std::shared_ptr<InprocTransport> open(InprocRegistry& registry, const TopicOptions& options,
                                               Pattern pattern, Role role, const TopicSpec& spec);
  InprocTransport(std::shared_ptr<ChannelMemory> memory, TopicOptions options, std::uint32_t participant)
      : ChannelTransport(std::move(memory), std::move(options), participant, false, "in-process channel") {}
};

}  // namespace icom::internal
