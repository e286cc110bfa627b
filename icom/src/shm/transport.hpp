#pragma once
// ShmTransport: topics between processes of one host, through one shared-memory segment
// (a file in the user's segment directory, see icom/shm_names.hpp) per topic. No daemon: the first endpoint
// creates the segment, the others attach, the last one to leave removes it; a segment whose participants all
// died is replaced.

#include <memory>
#include <string>
#include <string_view>

#include "channel/transport.hpp"

namespace icom::internal {

class __attribute__((visibility("hidden"))) ShmTransport final : public ChannelTransport {
 public:
  // Attaches to (or creates) the segment of `options.name` in `system`. @throws Error.
  static std::shared_ptr<ShmTransport> open(std::string_view system, const TopicOptions& options,
                                            Pattern pattern, Role role, const TopicSpec& spec);
  // The segment's file name in the user's segment directory (segment_file_name(), see
  // icom/shm_names.hpp).
  static std::string segment_name(std::string_view system, std::string_view topic);

  ShmTransport(std::shared_ptr<ChannelMemory> memory, TopicOptions options, std::uint32_t participant)
      : ChannelTransport(std::move(memory), std::move(options), participant, true, "shared-memory segment") {}
};

}  // namespace icom::internal
