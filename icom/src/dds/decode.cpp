#include "dds/decode.hpp"

#include <array>
#include <bit>
#include <cstring>

#include "dds/cdr_reader.hpp"

namespace icom::internal::dds {
namespace {

// The envelope's fixed block is little-endian on every host (icom/idl/icom_dds.idl).
template <class T>
T load_le(const std::byte* at) noexcept {
  T value;
  std::memcpy(&value, at, sizeof(T));
  if constexpr (std::endian::native != std::endian::little) value = byteswap(value);
  return value;
}
template <class T>
void store_le(std::uint8_t* at, T value) noexcept {
  if constexpr (std::endian::native != std::endian::little) value = byteswap(value);
  std::memcpy(at, &value, sizeof(T));
}

// Offsets in the fixed block (icom/idl/icom_dds.idl).
enum Offset : std::size_t {
  kVersion = 0,
  kFlags = 1,
  kReserved = 2,
  kPixelFormat = 4,
  kTypeId = 8,
  kSeq = 16,
  kPublishTime = 24,
  kCorrelation = 32,
  kOrigin = 40,
  kTarget = 48,
  kFrameSequence = 56,
  kTimestamp = 64,
  kUserTag = 72,
  kPayloadSize = 80,
  kWidth = 88,
  kHeight = 92,
  kStride = 96,
};
static_assert(kStride + 4 == kEnvelopeFixed);

constexpr std::uint32_t kLastPixelFormat = static_cast<std::uint32_t>(PixelFormat::interleaved_stereo8);

struct EncodingName {
  PixelFormat format;
  std::string_view name;
};
constexpr std::array<EncodingName, 13> kEncodings{{
    {PixelFormat::gray8, "mono8"},
    {PixelFormat::gray16, "mono16"},
    {PixelFormat::rgb8, "rgb8"},
    {PixelFormat::bgr8, "bgr8"},
    {PixelFormat::rgba8, "rgba8"},
    {PixelFormat::bayer_rggb8, "bayer_rggb8"},
    {PixelFormat::bayer_bggr8, "bayer_bggr8"},
    {PixelFormat::bayer_grbg8, "bayer_grbg8"},
    {PixelFormat::bayer_gbrg8, "bayer_gbrg8"},
    {PixelFormat::yuyv, "yuv422_yuy2"},
    {PixelFormat::disparity16, "16SC1"},
    {PixelFormat::float32, "32FC1"},
    {PixelFormat::interleaved_stereo8, "8UC2"},
}};

}  // namespace

std::string_view to_string(DecodeError error) noexcept {
  switch (error) {
    case DecodeError::ok: return "ok";
    case DecodeError::truncated: return "truncated sample (a length exceeds the bytes received)";
    case DecodeError::encoding: return "unknown CDR encapsulation";
    case DecodeError::type_mismatch: return "another message type (type id, pattern or kind differ)";
    case DecodeError::size_mismatch:
      return "size mismatch (struct size or frame payload_size vs payload length)";
    case DecodeError::too_large: return "payload above the topic's max_payload";
    case DecodeError::bad_cdr: return "its CDR does not decode as the topic's type";
    case DecodeError::bad_dimensions:
      return "absurd frame dimensions for its payload or unknown pixel format";
    case DecodeError::bad_string: return "bad string (no terminator or too long)";
    case DecodeError::trailing: return "bytes after the last field";
    case DecodeError::version:
      return "unknown envelope version (a peer with another icom wire format, or not an icom writer)";
  }
  return "?";
}

std::uint32_t bytes_per_pixel(PixelFormat format) noexcept {
  switch (format) {
    case PixelFormat::gray8:
    case PixelFormat::bayer_rggb8:
    case PixelFormat::bayer_bggr8:
    case PixelFormat::bayer_grbg8:
    case PixelFormat::bayer_gbrg8: return 1;
    case PixelFormat::gray16:
    case PixelFormat::yuyv:
    case PixelFormat::disparity16:
    case PixelFormat::interleaved_stereo8: return 2;
    case PixelFormat::rgb8:
    case PixelFormat::bgr8: return 3;
    case PixelFormat::rgba8:
    case PixelFormat::float32: return 4;
    case PixelFormat::unknown: return 0;
  }
  return 0;
}

std::string_view ros_encoding(PixelFormat format) noexcept {
  for (const auto& item : kEncodings) {
    if (item.format == format) return item.name;
  }
  return "8UC1";
}

PixelFormat from_ros_encoding(std::string_view encoding) noexcept {
  for (const auto& item : kEncodings) {
    if (item.name == encoding) return item.format;
  }
  if (encoding == "yuv422") return PixelFormat::yuyv;
  if (encoding == "16UC1") return PixelFormat::gray16;
  if (encoding == "8UC1") return PixelFormat::gray8;
  return PixelFormat::unknown;
}

DecodeError check_frame(const FrameHeader& header, std::size_t payload_size,
                        std::size_t max_payload) noexcept {
  if (header.payload_size != payload_size) return DecodeError::size_mismatch;
  if (payload_size > max_payload) return DecodeError::too_large;
  const auto format = static_cast<std::uint32_t>(header.pixel_format);
  if (format > kLastPixelFormat) return DecodeError::bad_dimensions;
  if (header.width > kMaxDimension || header.height > kMaxDimension) return DecodeError::bad_dimensions;
  const std::uint64_t bpp = bytes_per_pixel(header.pixel_format);
  const std::uint64_t row = static_cast<std::uint64_t>(header.width) * bpp;
  if (header.stride != 0 && header.stride < row) return DecodeError::bad_dimensions;
  const std::uint64_t stride = header.stride != 0 ? header.stride : row;
  if (stride * header.height > payload_size) return DecodeError::bad_dimensions;
  return DecodeError::ok;
}

void encode_fixed(const Envelope& fields, std::span<std::uint8_t, kEnvelopeFixed> out) noexcept {
  std::uint8_t* at = out.data();
  at[kVersion] = kEnvelopeVersion;
  at[kFlags] = fields.flags;
  at[kReserved] = 0;
  at[kReserved + 1] = 0;
  store_le(at + kPixelFormat, static_cast<std::uint32_t>(fields.header.pixel_format));
  store_le(at + kTypeId, fields.type_id);
  store_le(at + kSeq, fields.seq);
  store_le(at + kPublishTime, fields.publish_time_ns);
  store_le(at + kCorrelation, fields.correlation);
  store_le(at + kOrigin, fields.origin);
  store_le(at + kTarget, fields.target);
  store_le(at + kFrameSequence, fields.header.sequence);
  store_le(at + kTimestamp, fields.header.timestamp_ns);
  store_le(at + kUserTag, fields.header.user_tag);
  store_le(at + kPayloadSize, fields.header.payload_size);
  store_le(at + kWidth, fields.header.width);
  store_le(at + kHeight, fields.header.height);
  store_le(at + kStride, fields.header.stride);
}

DecodeError decode_envelope(std::span<const std::byte> cdr, const Expectation& expect,
                            Envelope& out) noexcept {
  CdrReader in;
  if (const auto opened = CdrReader::open(cdr, in); opened != DecodeError::ok) return opened;
  // The fixed block: one bounds check, then loads at fixed offsets (the same in XCDR1 and
  // XCDR2, and in either CDR byte order: it is an octet array).
  const std::byte* fixed = in.octets(kEnvelopeFixed);
  if (fixed == nullptr) return DecodeError::truncated;
  // The version first: a later layout may give the rest another meaning.
  if (std::to_integer<std::uint8_t>(fixed[kVersion]) != kEnvelopeVersion ||
      fixed[kReserved] != std::byte{0} || fixed[kReserved + 1] != std::byte{0}) {
    return DecodeError::version;
  }
  Envelope e;
  if (!in.bytes(e.data, e.data_size)) return DecodeError::truncated;
  if (!in.at_end()) return DecodeError::trailing;
  e.type_id = load_le<std::uint64_t>(fixed + kTypeId);
  e.flags = std::to_integer<std::uint8_t>(fixed[kFlags]);
  if (e.type_id != expect.type_id) return DecodeError::type_mismatch;
  if (((e.flags & kFlagFrame) != 0) != expect.frame || (e.flags & ~kFlagFrame) != 0)
    return DecodeError::type_mismatch;
  e.seq = load_le<std::uint64_t>(fixed + kSeq);
  e.publish_time_ns = load_le<std::int64_t>(fixed + kPublishTime);
  e.correlation = load_le<std::uint64_t>(fixed + kCorrelation);
  e.origin = load_le<std::uint64_t>(fixed + kOrigin);
  e.target = load_le<std::uint64_t>(fixed + kTarget);
  const auto pixel_format = load_le<std::uint32_t>(fixed + kPixelFormat);
  e.header.sequence = load_le<std::uint64_t>(fixed + kFrameSequence);
  e.header.timestamp_ns = load_le<std::int64_t>(fixed + kTimestamp);
  e.header.user_tag = load_le<std::uint64_t>(fixed + kUserTag);
  e.header.payload_size = load_le<std::uint64_t>(fixed + kPayloadSize);
  e.header.width = load_le<std::uint32_t>(fixed + kWidth);
  e.header.height = load_le<std::uint32_t>(fixed + kHeight);
  e.header.stride = load_le<std::uint32_t>(fixed + kStride);
  e.header.pixel_format = static_cast<PixelFormat>(pixel_format);
  if (expect.frame) {
    if (pixel_format > kLastPixelFormat) return DecodeError::bad_dimensions;
    if (const auto checked = check_frame(e.header, e.data_size, expect.max_payload);
        checked != DecodeError::ok)
      return checked;
  } else if (expect.variable) {
    if (e.data_size > expect.max_payload) return DecodeError::too_large;
  } else if (e.data_size != expect.message_size) {
    return DecodeError::size_mismatch;
  }
  out = e;
  return DecodeError::ok;
}

DecodeError decode_ros_image(std::span<const std::byte> cdr, std::size_t max_payload,
                             RosImage& out) noexcept {
  CdrReader in;
  if (const auto opened = CdrReader::open(cdr, in); opened != DecodeError::ok) return opened;
  RosImage image;
  if (!in.read(image.sec) || !in.read(image.nanosec)) return DecodeError::truncated;
  if (const auto text = in.string(image.frame_id, 255); text != DecodeError::ok) return text;
  if (!in.read(image.height) || !in.read(image.width)) return DecodeError::truncated;
  if (const auto text = in.string(image.encoding, 63); text != DecodeError::ok) return text;
  if (!in.read(image.is_bigendian) || !in.read(image.step) || !in.bytes(image.data, image.data_size)) {
    return DecodeError::truncated;
  }
  if (!in.at_end()) return DecodeError::trailing;
  if (const auto checked = check_ros_image(image, max_payload); checked != DecodeError::ok) return checked;
  out = image;
  return DecodeError::ok;
}

DecodeError check_ros_image(const RosImage& image, std::size_t max_payload) noexcept {
  if (image.data_size > max_payload) return DecodeError::too_large;
  if (image.is_bigendian > 1 || image.width > kMaxDimension || image.height > kMaxDimension ||
      image.nanosec >= 1000000000u) {
    return DecodeError::bad_dimensions;
  }
  // ROS: data holds `height` rows of `step` bytes, nothing before, between or after them.
  if (static_cast<std::uint64_t>(image.step) * image.height != image.data_size)
    return DecodeError::bad_dimensions;
  const std::uint64_t bpp = bytes_per_pixel(from_ros_encoding(image.encoding));
  if (static_cast<std::uint64_t>(image.width) * bpp > image.step && image.height != 0)
    return DecodeError::bad_dimensions;
  return DecodeError::ok;
}

FrameHeader frame_header_of(const RosImage& image) noexcept {
  FrameHeader header{};
  header.timestamp_ns = static_cast<std::int64_t>(image.sec) * 1000000000 + image.nanosec;
  header.width = image.width;
  header.height = image.height;
  header.stride = image.step;
  header.pixel_format = from_ros_encoding(image.encoding);
  header.payload_size = image.data_size;
  return header;
}

std::uint64_t type_id(std::string_view identity, std::size_t size0, std::size_t size1, bool frame,
                      int pattern) noexcept {
  std::uint64_t hash = 14695981039346656037ull;
  auto mix = [&](const void* data, std::size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      hash ^= bytes[i];
      hash *= 1099511628211ull;
    }
  };
  mix(identity.data(), identity.size());
  const std::uint64_t fields[4] = {frame ? 0 : size0, size1, frame ? 1u : 0u,
                                   static_cast<std::uint64_t>(pattern)};
  mix(fields, sizeof fields);
  return hash == 0 ? 1 : hash;
}

}  // namespace icom::internal::dds
