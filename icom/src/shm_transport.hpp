#pragma once
// ShmTransport: topics between processes of one host, through one POSIX shared-memory
// segment per topic. No daemon: the first endpoint creates the segment, the others attach,
// the last one to leave removes it; a segment whose participants all died is replaced.

#include <memory>
#include <string>
#include <string_view>

#include "channel_transport.hpp"

namespace icom::internal {

class __attribute__((visibility("hidden"))) ShmTransport final : public ChannelTransport {
 public:
  // Attaches to (or creates) the segment of `options.name` in `system`. @throws Error.
  static std::shared_ptr<ShmTransport> open(std::string_view system, const TopicOptions& options, Pattern pattern,
                                            Role role, const TopicSpec& spec);
  // "/icom.<uid>.<system>.<topic>.<hash>": characters outside [A-Za-z0-9_-] become '_',
  // long parts are cut, and the hash of the exact names keeps cut or mapped names apart.
  static std::string segment_name(std::string_view system, std::string_view topic);

  ShmTransport(std::shared_ptr<ChannelMemory> memory, TopicOptions options, std::uint32_t participant)
      : ChannelTransport(std::move(memory), std::move(options), participant, true, "shared-memory segment") {}
};

}  // namespace icom::internal
