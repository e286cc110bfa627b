// Generated IDL types on ROS 2 topics (`ros2 = true` on a topic whose spec has TypeOps), as
// rmw_cyclonedds puts a message on the wire: `rt/<name>` of the type's ROS 2 DDS name
// (`pkg::msg::dds_::Name_`, TypeInfo::ros2_name) in the default partition, keyless, XCDR1 only,
// no type information; the sample is `00 01 00 00`, the type's XCDR1 body (icom/idl/cdr.hpp),
// zero padding to 4. PUB-SUB only: ROS 2 has no PUSH-PULL, and services (REQ-REP) carry a
// request header this format does not write yet.
//
// What a slot holds (internal/type_ops.hpp): a type with strings or sequences, its CDR body,
// which goes out as it is (a large loaned slot from its own block, headroom and tailroom
// taking the header and the padding: no copy; else one copy into a serdata of ours, no
// re-serialising); a fixed type, the object, serialised by ops->cdr_write into the serdata.
// A received sample must be CDR little-endian (00 01; any options, trailing bytes ignored);
// big-endian and XCDR2 are refused (DecodeError::encoding), and the body is checked with
// ops->cdr_check before a byte reaches a slot. A ROS message has no icom sequence number or
// monotonic publish time: a received one is stamped on receipt.

#include <cstring>
#include <string>

#include "dds/cdr_serdata.hpp"
#include "dds/wire_format.hpp"
#include "icom/error.hpp"
#include "icom/idl/cdr_codec.hpp"
#include "icom/internal/type_ops.hpp"
#include "publish_clock.hpp"

namespace icom::internal::dds {
namespace {

constexpr std::size_t kEncapsulation = 4;

// Why the last sample this thread decoded was refused (decode() runs on the thread that takes
// the samples, which logs the refusal right after: refusal_detail()).
thread_local idl::CdrStatus last_refusal;

DecodeError decode_error_of(idl::CdrError error) noexcept {
  switch (error) {
    case idl::CdrError::ok: return DecodeError::ok;
    case idl::CdrError::truncated: return DecodeError::truncated;
    case idl::CdrError::bad_string: return DecodeError::bad_string;
    case idl::CdrError::too_large: return DecodeError::too_large;  // cdr_check: out of memory
    default: return DecodeError::bad_cdr;  // bool, enum, bound, value: the detail says which
  }
}

std::size_t padded(std::size_t size) noexcept {
  return (size + 3) / 4 * 4;
}

void write_encapsulation(std::byte* out) noexcept {
  out[0] = std::byte{0x00};
  out[1] = std::byte{0x01};  // CDR_LE (XCDR1, little-endian)
  out[2] = std::byte{0x00};  // options 0, as rmw_cyclonedds writes them
  out[3] = std::byte{0x00};
}

class Ros2TypedFormat final : public WireFormat {
 public:
  Ros2TypedFormat(const EndpointContext& endpoint, const TypeOps& ops, std::string type_name)
      : endpoint_(endpoint), ops_(ops), type_name_(std::move(type_name)) {}

  std::string_view topic_prefix() const noexcept override { return "rt/"; }
  const char* type_name() const noexcept override { return type_name_.c_str(); }

  DdsParticipant::Topic create_topic(DdsParticipant& participant, const std::string& name) const override {
    DdsParticipant::Topic topic;
    ddsi_sertype* sertype = make_cdr_sertype(type_name_.c_str(), &participant.recycler());
    topic.handle =
        dds_create_topic_sertype(participant.handle(), name.c_str(), &sertype, nullptr, nullptr, nullptr);
    if (topic.handle < 0)
      ddsi_sertype_unref(sertype);  // not Cyclone's unless the topic was made
    else
      topic.sertype = sertype;  // ours, or an equal one this domain had already
    return topic;
  }

  void set_qos(dds_qos_t* qos) const override {
    // Default partition (none set), XCDR1 as rmw_cyclonedds' endpoints (its sertype allows no other).
    const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(qos, 1, &xcdr1);
  }

  bool writes_from_slot() const noexcept override { return !ops_.fixed; }

  Result<void> write(const Writer& writer, const SlotView&, const Outgoing& message, std::uint64_t,
                     Block block) noexcept override {
    const auto& name = endpoint_.options.name;
    if (writer.sertype == nullptr || !is_cdr_sertype(writer.sertype)) return Result<void>(Errc::closed, name);
    if (ops_.fixed) return write_object(writer, message);
    if (kEncapsulation + message.size > UINT32_MAX - 4) {
      if (block.data != nullptr) endpoint_.participant.recycler().release(block);
      return Result<void>(Errc::too_large, name);
    }
    ddsi_serdata* serdata = nullptr;
    if (block.data != nullptr) {
      // The body is the slot's data, kSlotHeadroom into the block: the header goes just before
      // it, the padding into the tailroom after it.
      auto* body = const_cast<std::byte*>(message.data);
      std::byte* start = body - kEncapsulation;
      write_encapsulation(start);
      const std::size_t size = padded(kEncapsulation + message.size);
      std::memset(body + message.size, 0, size - kEncapsulation - message.size);
      serdata =
          wrap_cdr_block(writer.sertype, &endpoint_.participant.recycler(), block,
                         static_cast<std::size_t>(start - block.data), static_cast<std::uint32_t>(size));
    } else {
      std::byte* out = nullptr;
      serdata = make_cdr_serdata(writer.sertype, kEncapsulation + message.size, out);
      if (serdata != nullptr) {
        write_encapsulation(out);
        if (message.size != 0) std::memcpy(out + kEncapsulation, message.data, message.size);
      }
    }
    if (serdata == nullptr) return Result<void>(Errc::closed, name);
    return write_result(dds_writecdr(writer.handle, serdata), name);  // takes our reference
  }

  DecodeError decode(std::span<const std::byte> cdr, std::uint32_t, Incoming& out) const noexcept override {
    last_refusal = {};
    if (cdr.size() < kEncapsulation) return DecodeError::truncated;
    // 00 01: CDR little-endian (XCDR1). 00 00 is big-endian, 00 06 ... 00 0b XCDR2: refused.
    if (cdr[0] != std::byte{0x00} || cdr[1] != std::byte{0x01}) return DecodeError::encoding;
    const auto body = cdr.subspan(kEncapsulation);
    // A variable type's body is at most max_payload (its slots' limit), + a peer's padding to 4.
    if (body.size() > endpoint_.options.max_payload + 3) return DecodeError::too_large;
    idl::CdrStatus status = ops_.cdr_check(body);
    if (!status) {
      const DecodeError error = decode_error_of(status.error);
      try {
        last_refusal = std::move(status);
      } catch (...) {
      }
      return error;
    }
    out.frame = false;
    out.data = body.data();
    out.data_size = body.size();
    out.size = ops_.fixed ? ops_.object_size : body.size();
    out.publish_time_ns = PublishClock::monotonic_ns();
    return DecodeError::ok;
  }

  void place(const Incoming& in, std::byte* slot, bool adopted) const noexcept override {
    if (!ops_.fixed) return WireFormat::place(in, slot, adopted);  // the body, as received
    std::memset(slot, 0, ops_.object_size);  // a trivially copyable object: zero, then its members
    try {
      (void)ops_.cdr_read({in.data, in.data_size}, slot);  // checked by decode(): succeeds
    } catch (...) {                                        // a fixed type allocates nothing
    }
  }

  std::string refusal_detail() const override {
    if (last_refusal.error == idl::CdrError::ok) return {};
    std::string detail =
        " (" + std::string(type_name_) + ": " + std::string(idl::to_string(last_refusal.error));
    if (!last_refusal.path.empty()) detail += " in '" + last_refusal.path + "'";
    detail += " at body byte " + std::to_string(last_refusal.offset) + ")";
    return detail;
  }

 private:
  Result<void> write_object(const Writer& writer, const Outgoing& message) noexcept {
    const auto& name = endpoint_.options.name;
    if (message.size != ops_.object_size) return Result<void>(Errc::type_mismatch, name);
    const std::size_t body = ops_.cdr_size(message.data);
    std::byte* out = nullptr;
    ddsi_serdata* serdata = make_cdr_serdata(writer.sertype, kEncapsulation + body, out);
    if (serdata == nullptr) return Result<void>(Errc::closed, name);
    write_encapsulation(out);
    std::size_t written = 0;
    const idl::CdrStatus status = ops_.cdr_write(message.data, {out + kEncapsulation, body}, written);
    if (!status || written != body) {
      ddsi_serdata_unref(serdata);
      log_refused(status);
      return Result<void>(status.error == idl::CdrError::over_bound ? Errc::too_large : Errc::type_mismatch,
                          name);
    }
    return write_result(dds_writecdr(writer.handle, serdata), name);
  }

  void log_refused(const idl::CdrStatus& status) noexcept {
    auto& participant = endpoint_.participant;
    if (!participant.next_log()) return;
    try {
      participant.emit("topic '" + endpoint_.options.name + "' (ros2, " + type_name_ +
                       "): not sent: " + std::string(idl::to_string(status.error)) +
                       (status.path.empty() ? std::string() : " in '" + status.path + "'"));
    } catch (...) {
    }
  }

  EndpointContext endpoint_;
  const TypeOps& ops_;
  std::string type_name_;
};

}  // namespace

std::unique_ptr<WireFormat> make_ros2_typed_format(const EndpointContext& endpoint, const TopicSpec& spec) {
  const auto& options = endpoint.options;
  if (options.pattern == Pattern::push_pull) {
    throw Error("topic '" + options.name + "': ros2 = true is for PUB-SUB topics (ROS 2 has no PUSH-PULL)");
  }
  if (options.pattern == Pattern::req_rep) {
    throw Error("topic '" + options.name +
                "': ros2 = true on REQ-REP (ROS 2 services) is not supported yet; use PUB-SUB");
  }
  const TypeOps& ops = *spec.ops[0];
  const auto info = ops.describe();
  if (info == nullptr || info->ros2_name.empty()) {
    throw Error("topic '" + options.name + "': ros2 = true needs a type with a ROS 2 name, and '" +
                (info != nullptr ? info->name : spec.identity) +
                "' has none (ROS 2 types are structs in a module `<package>::msg`)");
  }
  return std::make_unique<Ros2TypedFormat>(endpoint, ops, info->ros2_name);
}

}  // namespace icom::internal::dds
