// The ROS 2 image on DDS, as rmw_cyclonedds names it: `rt/<name>` of type
// sensor_msgs::msg::dds_::Image_ (icom/idl/ros2_image.idl) in the default partition, keyless,
// XCDR1; PUB-SUB frames only (`ros2 = true`). Cyclone's own serdata from the idlc descriptor
// serialises what icom writes; icom reads the received CDR itself (dds::decode_ros_image). A
// ROS image carries no writer's sequence number or monotonic publish time: a received one is
// stamped on receipt.

#include <algorithm>
#include <climits>
#include <cstring>

#include "dds/wire_format.hpp"
#include "icom/error.hpp"
#include "publish_clock.hpp"
#include "ros2_image.h"

namespace icom::internal::dds {
namespace {

class Ros2ImageFormat final : public WireFormat {
 public:
  explicit Ros2ImageFormat(const EndpointContext& endpoint) : endpoint_(endpoint) {}

  std::string_view topic_prefix() const noexcept override { return "rt/"; }
  const char* type_name() const noexcept override { return sensor_msgs_msg_dds__Image__desc.m_typename; }

  DdsParticipant::Topic create_topic(DdsParticipant& participant, const std::string& name) const override {
    DdsParticipant::Topic topic;
    topic.handle = dds_create_topic(participant.handle(), &sensor_msgs_msg_dds__Image__desc, name.c_str(),
                                    nullptr, nullptr);
    return topic;
  }

  void set_qos(dds_qos_t*) const override {}  // ROS 2 endpoints are in the default partition

  Result<void> write(const Writer& writer, const SlotView&, const Outgoing& message, std::uint64_t,
                     Block) noexcept override {
    const auto& options = endpoint_.options;
    const auto& header = *message.header;
    sensor_msgs_msg_dds__Image_ image{};
    const std::int64_t stamp = header.timestamp_ns;
    image.header.stamp.sec = static_cast<std::int32_t>(stamp / 1000000000);
    image.header.stamp.nanosec = static_cast<std::uint32_t>(stamp % 1000000000);
    if (stamp < 0 && image.header.stamp.nanosec != 0) {  // floor, so nanosec stays in 0 ... 1e9-1
      image.header.stamp.sec -= 1;
      image.header.stamp.nanosec = static_cast<std::uint32_t>(stamp % 1000000000 + 1000000000);
    }
    image.header.frame_id = const_cast<char*>(options.ros2_frame_id.c_str());
    image.height = header.height;
    image.width = header.width;
    const std::string_view encoding = ros_encoding(header.pixel_format);
    char encoding_text[32] = {};
    std::memcpy(encoding_text, encoding.data(), std::min(encoding.size(), sizeof encoding_text - 1));
    image.encoding = encoding_text;
    image.is_bigendian = 0;
    image.step = header.stride != 0 ? header.stride : header.width * bytes_per_pixel(header.pixel_format);
    // What every ROS reader would refuse is refused here (icom's own: dds::decode_ros_image): a
    // ROS image's data is exactly `height` rows of `step` bytes, so a frame whose payload holds
    // more than its image (a header before the rows, other images after them) cannot be sent as
    // one; a ROS consumer would see the rows shifted.
    RosImage view;
    view.sec = image.header.stamp.sec;
    view.nanosec = image.header.stamp.nanosec;
    view.height = image.height;
    view.width = image.width;
    view.encoding = encoding;
    view.step = image.step;
    view.data_size = message.size;
    if (check_ros_image(view, options.max_payload) != DecodeError::ok || stamp / 1000000000 > INT32_MAX ||
        stamp / 1000000000 < INT32_MIN) {
      log_refused(view, encoding);
      return Result<void>(Errc::type_mismatch, options.name);
    }
    image.data._buffer = reinterpret_cast<std::uint8_t*>(const_cast<std::byte*>(message.data));
    image.data._length = static_cast<std::uint32_t>(message.size);
    image.data._maximum = image.data._length;
    image.data._release = false;
    return write_result(dds_write(writer.handle, &image), options.name);
  }

  DecodeError decode(std::span<const std::byte> cdr, std::uint32_t, Incoming& out) const noexcept override {
    RosImage image;
    if (const auto error = decode_ros_image(cdr, endpoint_.options.max_payload, image);
        error != DecodeError::ok)
      return error;
    out.frame = true;
    out.header = frame_header_of(image);
    out.data = image.data;
    out.data_size = image.data_size;
    out.size = sizeof(FrameHeader) + image.data_size;
    out.publish_time_ns = PublishClock::monotonic_ns();
    return DecodeError::ok;
  }

 private:
  void log_refused(const RosImage& view, std::string_view encoding) noexcept {
    auto& participant = endpoint_.participant;
    if (!participant.next_log()) return;
    try {
      participant.emit("topic '" + endpoint_.options.name +
                       "' (ros2): not sent, not a valid sensor_msgs/Image: " + "step " +
                       std::to_string(view.step) + " x height " + std::to_string(view.height) + " = " +
                       std::to_string(std::uint64_t{view.step} * view.height) + " B, data " +
                       std::to_string(view.data_size) + " B (" + std::string(encoding) + ", width " +
                       std::to_string(view.width) + ")");
    } catch (...) {
    }
  }

  EndpointContext endpoint_;
};

}  // namespace

std::unique_ptr<WireFormat> make_ros2_image_format(const EndpointContext& endpoint, const TopicSpec& spec) {
  if (!spec.frame) {
    throw Error("topic '" + endpoint.options.name +
                "': ros2 = true carries frames (sensor_msgs/Image), not '" + spec.identity + "'");
  }
  return std::make_unique<Ros2ImageFormat>(endpoint);
}

}  // namespace icom::internal::dds
