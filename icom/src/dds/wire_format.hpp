#pragma once
// WireFormat: what the samples of one icom topic are on DDS, and how they are written and read.
//
// An endpoint chooses its format once, when it is made (WireFormat::of); its DdsTransport then
// calls the format's functions per message, with everything else (slots, routing, waiting,
// counting, logging of rejected samples) the transport's own, the same for every format.
// Formats today:
//  - icom's envelope (envelope_format.cpp): `icom/<name>` of type icom_dds::Envelope2 in the
//    partition `icom.<system>`; every icom type and pattern; icom's own serdata, so a large
//    loaned message goes out from its slot and a large received one becomes the reader's slot.
//  - the ROS 2 image (ros2_image_format.cpp): `rt/<name>` of type sensor_msgs::msg::dds_::Image_
//    in the default partition; PUB-SUB frames; Cyclone's serdata from the idlc descriptor.
//  - ROS 2 messages of generated types (ros2_typed_format.cpp): `rt/<name>` of the type's ROS 2
//    name (`pkg::msg::dds_::Name_`), XCDR1, default partition; PUB-SUB; a serdata of bytes
//    (cdr_serdata.hpp) over the CDR the slot holds or ops->cdr_write makes.
// A format decides: the DDS topic's name prefix and type (type name, the descriptor or
// sertype, and with it whether the type has a key and how Cyclone serialises it), its part of
// the endpoints' QoS (partition, data representation), how one message is written from icom's
// bytes (the caller's, a slot's, or the slot's own memory), and how one received sample (its
// CDR bytes) is checked, decoded and placed into an icom slot. A sample the format refuses
// counts in the reader's `dropped` and is logged with the DecodeError's text (dds/decode.hpp).
// A new format is a new file implementing this class, and one line in WireFormat::of.

#include <dds/dds.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "dds/decode.hpp"
#include "dds/participant.hpp"
#include "dds/recycler.hpp"
#include "icom/internal/topic_transport.hpp"

namespace icom::internal::dds {

// One message to write: for frames a header and its payload, for structs the bytes; wherever
// they are (a slot of ours, a bridged slot, the caller's memory).
struct Outgoing {
  const FrameHeader* header = nullptr;  // frames only
  const std::byte* data = nullptr;      // the payload (frames), the message (structs)
  std::size_t size = 0;                 // bytes at data
};

// The DDS writer of an endpoint.
struct Writer {
  dds_entity_t handle = 0;
  const ddsi_sertype* sertype = nullptr;  // its topic's sertype, when the format made one
  std::uint32_t lane = 0;                 // the lane it writes (1: replies)
};

// One received message, decoded and checked; `data` points into the received bytes.
struct Incoming {
  bool frame = false;
  FrameHeader header{};  // frames: payload_size is data_size
  const std::byte* data = nullptr;
  std::size_t data_size = 0;  // bytes at data: the payload (frames), the message (structs)
  std::size_t size = 0;       // bytes of slot it takes (a frame's header included)
  // The stamps of the slot: what the writer sent, or what the format makes of the sample.
  std::uint64_t sequence = 0;
  std::int64_t publish_time_ns = 0;
  std::uint64_t correlation = 0;  // REQ-REP
  std::uint64_t origin = 0;       // REQ-REP
  std::uint64_t target = 0;       // the reader it is addressed to; 0: every reader
  // `data` lies in the received block (icom's serdata) with room before it for a frame
  // header (the format's own prefix, decoded by now): the reader's slot may be that block.
  bool in_place = false;
};

// What a format serves: one endpoint's topic. The references outlive the format (its
// DdsTransport holds them).
struct EndpointContext {
  DdsParticipant& participant;
  const TopicOptions& options;
  const Expectation* expect;  // per lane: [0] messages or requests, [1] replies
};

// One per endpoint, made with it. write() runs on the endpoint's thread, decode() and place()
// on the thread that takes its samples (the endpoint's, or Cyclone's with a handler),
// create_topic() under the participant's lock; the rest while the endpoint is made.
class WireFormat {
 public:
  // The format of the topic `endpoint` describes, carrying messages of `spec`.
  // @throws Error when the options ask for a format that cannot carry `spec`.
  static std::unique_ptr<WireFormat> of(const EndpointContext& endpoint, const TopicSpec& spec);
  virtual ~WireFormat() = default;

  // ---- at creation ----
  // What the DDS topic's name starts with, before icom's (sanitised) topic name.
  virtual std::string_view topic_prefix() const noexcept = 0;
  // The DDS type's name, for messages.
  virtual const char* type_name() const noexcept = 0;
  // The DDS topic `name` of this format's type in `participant` (DdsParticipant::topic makes
  // each once); a negative handle when Cyclone refused it.
  virtual DdsParticipant::Topic create_topic(DdsParticipant& participant, const std::string& name) const = 0;
  // The format's part of the QoS of the endpoint's readers and writers.
  virtual void set_qos(dds_qos_t* qos) const = 0;
  // Whether a message may go out from the memory of the slot it was loaned in: write() then
  // gets the slot's block when the message is large (see DdsTransport::send).
  virtual bool writes_from_slot() const noexcept { return false; }

  // ---- per message ----
  // Writes `message` with the stamps of `slot` (sequence, publish time, correlation, origin)
  // for reader `target` (0: every reader). `block`: empty, or (writes_from_slot() only) the
  // block of our slot `slot`, kSlotHeadroom bytes before its data; the format's from now on.
  virtual Result<void> write(const Writer& writer, const SlotView& slot, const Outgoing& message,
                             std::uint64_t target, Block block) noexcept = 0;
  // Checks and decodes one received sample of lane `lane`: `cdr` starts with the
  // encapsulation header. An error says why the sample is refused.
  virtual DecodeError decode(std::span<const std::byte> cdr, std::uint32_t lane,
                             Incoming& out) const noexcept = 0;
  // Writes a decoded message into `slot` (`in.size` bytes): a frame's header and its payload,
  // or the message. `adopted`: the slot is the received block, `in.data` is in place already.
  virtual void place(const Incoming& in, std::byte* slot, bool adopted) const noexcept;
  // More about the last refusal of decode() on this thread, for the log line after the
  // DecodeError's text (" (what, where)"); empty when the error says it all.
  virtual std::string refusal_detail() const { return {}; }
};

// What a dds_write() or dds_writecdr() of topic `topic` returned, as icom's result.
Result<void> write_result(dds_return_t written, const std::string& topic) noexcept;

// The formats, for WireFormat::of. @throws Error as WireFormat::of.
std::unique_ptr<WireFormat> make_envelope_format(const EndpointContext& endpoint);
std::unique_ptr<WireFormat> make_ros2_image_format(const EndpointContext& endpoint, const TopicSpec& spec);
std::unique_ptr<WireFormat> make_ros2_typed_format(const EndpointContext& endpoint, const TopicSpec& spec);

}  // namespace icom::internal::dds
