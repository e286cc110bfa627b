#pragma once
// Decoding and validation of samples received over DDS. Every sample a DDS reader takes goes
// through these functions before a byte of it reaches an icom slot: they read the CDR bytes
// (XCDR1 or XCDR2, either byte order) of the icom envelope or of a ROS 2 sensor_msgs/Image,
// check every length against the bytes there are and every field against the topic's type,
// and say why they refuse a sample. No Cyclone dependency, so the fuzz target and the unit
// tests drive them directly on arbitrary bytes. The envelope's fixed block (its layout is
// documented in icom/idl/icom_dds.idl) is also written here, by encode_fixed(), so that
// writing and reading it share one definition of the offsets.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "icom/frame.hpp"

namespace icom::internal {
struct TypeOps;  // icom/internal/type_ops.hpp
}

namespace icom::internal::dds {

enum class DecodeError : std::uint8_t {
  ok = 0,
  truncated,       // fewer bytes than the fields (or a length) claim
  encoding,        // unknown CDR encapsulation
  type_mismatch,   // another icom type, pattern or kind (frame vs struct)
  size_mismatch,   // struct size, or frame payload_size vs the payload's length
  too_large,       // payload above the topic's max_payload
  bad_dimensions,  // absurd width/height/stride for the payload, unknown pixel format
  bad_string,      // a string without terminator or too long
  trailing,        // bytes after the last field (beyond CDR padding)
  version,         // an envelope version (or reserved bytes) this icom does not write
  bad_cdr,         // a generated type's CDR that does not decode (idl/cdr.hpp's checks)
};
std::string_view to_string(DecodeError error) noexcept;

inline constexpr std::uint8_t kFlagFrame = 1;
// icom_dds::Envelope2: the fixed block's size and the version byte it starts with.
inline constexpr std::size_t kEnvelopeFixed = 100;
inline constexpr std::uint8_t kEnvelopeVersion = 2;
inline constexpr std::uint32_t kMaxDimension = 1u << 16;  // width and height

// What a reader expects: its type id and the size limits of its topic.
struct Expectation {
  std::uint64_t type_id = 0;
  bool frame = false;
  std::size_t message_size = 0;  // structs: exactly this many bytes
  std::size_t max_payload = 0;   // frames, variable types: at most this many payload bytes
  bool variable = false;         // a generated type's CDR body of any size up to max_payload
  const TypeOps* ops = nullptr;  // a generated type: its CDR checks (variable types)
};

// The fields of an icom_dds::Envelope2; `data` points into the decoded bytes (no copy).
struct Envelope {
  std::uint64_t type_id = 0;
  std::uint64_t seq = 0;
  std::int64_t publish_time_ns = 0;
  std::uint64_t correlation = 0;
  std::uint64_t origin = 0;
  std::uint64_t target = 0;
  FrameHeader header{};  // frames: payload_size is the payload's length
  std::uint8_t flags = 0;
  const std::byte* data = nullptr;
  std::size_t data_size = 0;
};

// Writes the fixed block of an envelope (version, flags and every field but data, at the
// little-endian offsets of icom/idl/icom_dds.idl); `data` and `data_size` are not part of it.
void encode_fixed(const Envelope& fields, std::span<std::uint8_t, kEnvelopeFixed> out) noexcept;

// A ROS 2 sensor_msgs/msg/Image; views point into the decoded bytes.
struct RosImage {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  std::string_view frame_id;
  std::uint32_t height = 0;
  std::uint32_t width = 0;
  std::string_view encoding;
  std::uint8_t is_bigendian = 0;
  std::uint32_t step = 0;
  const std::byte* data = nullptr;
  std::size_t data_size = 0;
};

// `cdr` starts with the 4-byte encapsulation header.
DecodeError decode_envelope(std::span<const std::byte> cdr, const Expectation& expect,
                            Envelope& out) noexcept;
DecodeError decode_ros_image(std::span<const std::byte> cdr, std::size_t max_payload, RosImage& out) noexcept;
// The checks decode_ros_image() makes of a parsed image (the writer makes them before sending):
// data within max_payload, is_bigendian 0 or 1, dimensions within kMaxDimension, nanosec below
// 1e9, `step * height == data_size` exactly and `step >= width * bytes per pixel`.
DecodeError check_ros_image(const RosImage& image, std::size_t max_payload) noexcept;

// A frame header against its payload: dimensions within kMaxDimension, a known pixel format,
// stride * height within the payload, stride >= width * bytes per pixel. Used on both ends.
DecodeError check_frame(const FrameHeader& header, std::size_t payload_size,
                        std::size_t max_payload) noexcept;

// Bytes per pixel of a format; 0 when it has no fixed one (unknown, yuyv counts 2).
std::uint32_t bytes_per_pixel(PixelFormat format) noexcept;
// ROS 2 image encodings (sensor_msgs/image_encodings.hpp) for our pixel formats and back.
std::string_view ros_encoding(PixelFormat format) noexcept;
PixelFormat from_ros_encoding(std::string_view encoding) noexcept;
// A ROS image as an icom frame header (timestamp = sec * 1e9 + nanosec).
FrameHeader frame_header_of(const RosImage& image) noexcept;

// The type id an icom topic puts into every envelope: identifies message type, size and pattern.
std::uint64_t type_id(std::string_view identity, std::size_t size0, std::size_t size1, bool frame,
                      int pattern) noexcept;

}  // namespace icom::internal::dds
