// icom's envelope on DDS: `icom/<name>` of type icom_dds::Envelope2 (a fixed block of
// little-endian fields, then the bytes: icom/idl/icom_dds.idl) in the partition
// `icom.<system>`, keyless, XCDR1; every icom type and pattern. Its sertype is icom's own
// (envelope_serdata.hpp): a large message loaned from a slot goes out from the slot's memory,
// with the CDR prefix written into the headroom before it, and a large received one may
// become the reader's slot (Incoming::in_place).

#include <dds/ddsi/ddsi_serdata.h>

#include <cstdint>

#include "dds/envelope_serdata.hpp"
#include "dds/wire_format.hpp"
#include "icom/error.hpp"
#include "icom/internal/type_ops.hpp"
#include "icom_dds.h"

namespace icom::internal::dds {
namespace {

static_assert(sizeof(icom_dds_Envelope2::fields) == kEnvelopeFixed,
              "icom/idl/icom_dds.idl and dds/decode.hpp disagree on the envelope's fixed block");
static_assert(sizeof(FrameHeader) <= kEnvelopePrefix, "a frame header fits in the envelope's prefix");

class EnvelopeFormat final : public WireFormat {
 public:
  explicit EnvelopeFormat(const EndpointContext& endpoint) : endpoint_(endpoint) {}

  std::string_view topic_prefix() const noexcept override { return "icom/"; }
  const char* type_name() const noexcept override { return icom_dds_Envelope2_desc.m_typename; }

  DdsParticipant::Topic create_topic(DdsParticipant& participant, const std::string& name) const override {
    DdsParticipant::Topic topic;
    ddsi_sertype* sertype = make_envelope_sertype(&participant.recycler());
    topic.handle =
        dds_create_topic_sertype(participant.handle(), name.c_str(), &sertype, nullptr, nullptr, nullptr);
    if (topic.handle < 0)
      ddsi_sertype_unref(sertype);  // not Cyclone's unless the topic was made
    else
      topic.sertype = sertype;  // ours, or an equal one this domain had already
    return topic;
  }

  void set_qos(dds_qos_t* qos) const override {
    dds_qset_partition1(qos, endpoint_.participant.partition().c_str());
  }

  bool writes_from_slot() const noexcept override { return true; }

  Result<void> write(const Writer& writer, const SlotView& slot, const Outgoing& message,
                     std::uint64_t target, Block block) noexcept override {
    if (block.data != nullptr) return write_serialised(writer, slot, message, target, block);
    return write_sample(writer, slot, message, target);
  }

  DecodeError decode(std::span<const std::byte> cdr, std::uint32_t lane,
                     Incoming& out) const noexcept override {
    const Expectation& expect = endpoint_.expect[lane];
    Envelope envelope;
    if (const auto error = decode_envelope(cdr, expect, envelope); error != DecodeError::ok) return error;
    // A generated type's body is checked here, where a refusal is counted and logged with
    // the peer; the reader decodes it again into its object.
    if (expect.variable && !expect.ops->cdr_check({envelope.data, envelope.data_size}))
      return DecodeError::bad_cdr;
    out.frame = expect.frame;
    out.header = envelope.header;
    out.data = envelope.data;
    out.data_size = envelope.data_size;
    out.size = expect.frame ? sizeof(FrameHeader) + envelope.data_size : envelope.data_size;
    out.sequence = envelope.seq;
    out.publish_time_ns = envelope.publish_time_ns;
    out.correlation = envelope.correlation;
    out.origin = envelope.origin;
    out.target = envelope.target;
    // A frame's header goes over the CDR prefix, decoded by now, just before the payload.
    out.in_place = true;
    return DecodeError::ok;
  }

 private:
  void encode_fields(const Writer& writer, const SlotView& slot, const Outgoing& message,
                     std::uint64_t target, std::uint8_t* out) const noexcept {
    Envelope fields;
    fields.type_id = endpoint_.expect[writer.lane].type_id;
    fields.seq = slot.sequence;
    fields.publish_time_ns = slot.publish_time_ns;
    fields.correlation = slot.correlation;
    fields.origin = slot.origin;
    fields.target = target;
    if (message.header != nullptr) {
      fields.header = *message.header;
      fields.flags = kFlagFrame;
    }
    encode_fixed(fields, std::span<std::uint8_t, kEnvelopeFixed>(out, kEnvelopeFixed));
  }

  // The zero-copy write of a message in our slot, whose block is `block`: the CDR prefix goes
  // just before the payload, the block becomes the serdata's (dds_writecdr).
  Result<void> write_serialised(const Writer& writer, const SlotView& slot, const Outgoing& message,
                                std::uint64_t target, Block block) noexcept {
    // The payload ends within the slot, the slot within the block's tailroom; the prefix starts
    // within the headroom (a frame's header, read by now, may be overwritten).
    std::uint8_t fields[kEnvelopeFixed];
    encode_fields(writer, slot, message, target, fields);
    auto* payload = const_cast<std::byte*>(message.data);
    std::byte* start = payload - kEnvelopePrefix;
    const auto length = static_cast<std::uint32_t>(message.size);
    const std::uint32_t size = write_prefix(start, fields, length);  // and the padding
    ddsi_serdata* serdata = make_serialised(writer.sertype, &endpoint_.participant.recycler(), block,
                                            static_cast<std::size_t>(start - block.data), size);
    if (serdata == nullptr) return Result<void>(Errc::closed, endpoint_.options.name);
    const dds_return_t written = dds_writecdr(writer.handle, serdata);  // takes our reference
    return write_result(written, endpoint_.options.name);
  }

  // The write of a message wherever it is, serialised by icom's sertype into a recycled block.
  Result<void> write_sample(const Writer& writer, const SlotView& slot, const Outgoing& message,
                            std::uint64_t target) noexcept {
    // One octet array for all the fields: one copy of one block into the serialised sample (and
    // one bounds check on receipt), not sixteen typed members.
    icom_dds_Envelope2 envelope;
    encode_fields(writer, slot, message, target, envelope.fields);
    // Cyclone only reads the sequence (serialises it): the caller's bytes stay const.
    envelope.data._buffer = reinterpret_cast<std::uint8_t*>(const_cast<std::byte*>(message.data));
    envelope.data._length = static_cast<std::uint32_t>(message.size);
    envelope.data._maximum = envelope.data._length;
    envelope.data._release = false;
    return write_result(dds_write(writer.handle, &envelope), endpoint_.options.name);
  }

  EndpointContext endpoint_;
};

}  // namespace

std::unique_ptr<WireFormat> make_envelope_format(const EndpointContext& endpoint) {
  return std::make_unique<EnvelopeFormat>(endpoint);
}

}  // namespace icom::internal::dds
