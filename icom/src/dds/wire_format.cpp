#include "dds/wire_format.hpp"

#include <cstring>

namespace icom::internal::dds {

std::unique_ptr<WireFormat> WireFormat::of(const EndpointContext& endpoint, const TopicSpec& spec) {
  if (endpoint.options.ros2 && spec.ops[0] != nullptr) return make_ros2_typed_format(endpoint, spec);
  if (endpoint.options.ros2) return make_ros2_image_format(endpoint, spec);
  return make_envelope_format(endpoint);
}

Result<void> write_result(dds_return_t written, const std::string& topic) noexcept {
  if (written == DDS_RETCODE_TIMEOUT) return Result<void>(Errc::timeout, topic);
  if (written < 0) return Result<void>(Errc::closed, topic);
  return {};
}

void WireFormat::place(const Incoming& in, std::byte* slot, bool adopted) const noexcept {
  std::byte* message = slot;
  if (in.frame) {
    *reinterpret_cast<FrameHeader*>(slot) = in.header;
    message += sizeof(FrameHeader);
  }
  if (!adopted && in.data_size != 0) std::memcpy(message, in.data, in.data_size);
}

}  // namespace icom::internal::dds
