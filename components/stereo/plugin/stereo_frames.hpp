#pragma once
/// @file stereo_frames.hpp
/// @brief The icom::Frame layouts of the stereo pipeline, shared by acquisition, stereo and
/// transfer (and by anything else that reads their topics, e.g. a remote viewer).
///
/// Every frame's FrameHeader::user_tag holds a tag: bits 32..63 = kTagMagic ("STR1"),
/// bits 0..7 = FrameKind, bits 8..15 = number of cameras (raw frames), bits 16..23 = the
/// icom::PixelFormat of each sensor (raw frames: gray8 or a bayer_*8 format).
/// sequence counts stereo pairs from 1 (acquisition), timestamp_ns is CLOCK_MONOTONIC at
/// acquisition, and both are carried unchanged to the result frame.
///
/// | kind   | width, height   | stride            | pixel_format            | payload |
/// |--------|-----------------|-------------------|-------------------------|---------|
/// | pair   | one image       | bytes of one row  | gray8, bgr8, bayer_*8   | left rows, then right rows (2 * height * stride) |
/// | raw    | one camera      | n * width         | interleaved_stereo8     | height raw rows; byte i of a pixel group is camera byte_map[i] |
/// | result | disparity       | 2 * width         | gray16                  | ResultInfo (256 B), disparity rows (uint16, KITTI: d * 256, 0 = invalid), rectified left gray rows (width B each) |
///
/// gray16 rather than icom's disparity16 (which is 1/16 px) because the result is KITTI
/// scaled (1/256 px), the convention other tools read.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>

#include <icom/frame.hpp>

namespace stereo::pipeline {

inline constexpr std::uint64_t kTagMagic = 0x53545231;  // "STR1"

/// @brief What a frame of the pipeline carries.
enum class FrameKind : std::uint8_t { pair = 1, raw = 2, result = 3 };

/// @brief The user_tag of a frame.
constexpr std::uint64_t make_tag(FrameKind kind, int cameras = 2,
                                 icom::PixelFormat sensor = icom::PixelFormat::gray8) noexcept {
  return (kTagMagic << 32) | static_cast<std::uint64_t>(kind) | (static_cast<std::uint64_t>(cameras & 0xff) << 8) |
         (static_cast<std::uint64_t>(static_cast<std::uint32_t>(sensor) & 0xff) << 16);
}
constexpr bool tag_valid(std::uint64_t tag) noexcept { return (tag >> 32) == kTagMagic; }
constexpr FrameKind tag_kind(std::uint64_t tag) noexcept { return static_cast<FrameKind>(tag & 0xff); }
constexpr int tag_cameras(std::uint64_t tag) noexcept { return static_cast<int>((tag >> 8) & 0xff); }
constexpr icom::PixelFormat tag_sensor(std::uint64_t tag) noexcept {
  return static_cast<icom::PixelFormat>((tag >> 16) & 0xff);
}

/// @brief Bytes per pixel of the pair formats (0 for formats a pair frame does not use).
constexpr int bytes_per_pixel(icom::PixelFormat format) noexcept {
  switch (format) {
    case icom::PixelFormat::gray8:
    case icom::PixelFormat::bayer_rggb8:
    case icom::PixelFormat::bayer_bggr8:
    case icom::PixelFormat::bayer_grbg8:
    case icom::PixelFormat::bayer_gbrg8: return 1;
    case icom::PixelFormat::bgr8: return 3;
    default: return 0;
  }
}
constexpr bool is_bayer(icom::PixelFormat format) noexcept {
  return format == icom::PixelFormat::bayer_rggb8 || format == icom::PixelFormat::bayer_bggr8 ||
         format == icom::PixelFormat::bayer_grbg8 || format == icom::PixelFormat::bayer_gbrg8;
}

/// @brief Per-stage processing times of one frame in the stereo stage, milliseconds
/// (0 = stage not run).
struct StageTimes {
  float deinterleave = 0;
  float demosaic = 0;  ///< Bayer -> gray (fused bilinear + lightness) or Bayer -> BGR
  float gray = 0;      ///< BGR -> gray
  float rectify = 0;
  float features = 0;  ///< census backend only; otherwise included in matching
  float matching = 0;
  float speckle = 0;   ///< census backend only
  float total = 0;     ///< from receiving the pair to publishing the result
};

/// @brief The first 256 bytes of a result frame's payload.
struct alignas(64) ResultInfo {
  std::uint32_t version = 1;
  std::uint32_t replica = 0;      ///< which stereo replica produced it
  std::int32_t min_disparity = 0;
  std::int32_t num_disparities = 0;
  std::int64_t processed_ns = 0;  ///< CLOCK_MONOTONIC when the result was published
  StageTimes times;
  std::uint32_t has_q = 0;        ///< 1: q holds the reprojection matrix of the calibration
  std::uint32_t reserved = 0;
  double q[16] = {};              ///< cv::stereoRectify's Q, row major
  char backend[16] = {};          ///< "census", "opencv-bm", "opencv-sgbm"
  float delta_d = 0;              ///< smallest disparity step, px (1/256, 1/16 or 1); 0 = unknown
};
static_assert(sizeof(ResultInfo) == 256);

/// @brief Payload bytes of a result frame for a width x height disparity.
constexpr std::size_t result_payload_size(int width, int height) noexcept {
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  return sizeof(ResultInfo) + pixels * 2 + pixels;
}

/// @brief Typed access to a result frame's payload (const or mutable bytes).
/// @note A view: thread-safety is that of the payload it points into.
template <class Byte>
struct ResultLayout {
  static_assert(sizeof(Byte) == 1);
  Byte* base = nullptr;
  int width = 0;
  int height = 0;

  /// @throws std::runtime_error when the payload is too small for width x height.
  ResultLayout(std::span<Byte> payload, int w, int h) : base(payload.data()), width(w), height(h) {
    if (w <= 0 || h <= 0 || payload.size() < result_payload_size(w, h)) {
      throw std::runtime_error("result frame: payload of " + std::to_string(payload.size()) + " bytes is too small for " +
                               std::to_string(w) + "x" + std::to_string(h));
    }
  }
  auto* info() const { return reinterpret_cast<std::conditional_t<std::is_const_v<Byte>, const ResultInfo, ResultInfo>*>(base); }
  auto* disparity() const {
    return reinterpret_cast<std::conditional_t<std::is_const_v<Byte>, const std::uint16_t, std::uint16_t>*>(
        base + sizeof(ResultInfo));
  }
  Byte* left() const { return base + sizeof(ResultInfo) + static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 2; }
};

/// @brief Copies a backend name into ResultInfo::backend (truncated, NUL-terminated).
inline void set_backend(ResultInfo& info, std::string_view name) noexcept {
  const auto n = std::min(name.size(), sizeof(info.backend) - 1);
  std::memcpy(info.backend, name.data(), n);
  info.backend[n] = '\0';
}

}  // namespace stereo::pipeline
