#pragma once
/// @file frame.hpp
/// @brief The image message: a fixed FrameHeader followed by a variable-size payload.

#include <cstdint>

namespace icom {

/// @brief Pixel layout of a frame's payload.
enum class PixelFormat : std::uint32_t {
  unknown = 0,
  gray8,
  gray16,
  rgb8,
  bgr8,
  rgba8,
  bayer_rggb8,
  bayer_bggr8,
  bayer_grbg8,
  bayer_gbrg8,
  yuyv,
  disparity16,  ///< fixed point, 1/16 pixel
  float32,
  interleaved_stereo8,  ///< two 8-bit images, byte-interleaved (left, right, left, ...)
};

/// @brief Metadata of one frame; lives at the start of the slot, the payload follows it.
///
/// payload_size is set by the loan (and may be reduced with FrameLoan::resize()); the other
/// fields belong to the application. One cache line, so the payload starts aligned.
struct alignas(64) FrameHeader {
  std::uint64_t sequence = 0;      ///< the application's frame counter
  std::int64_t timestamp_ns = 0;   ///< capture time (CLOCK_MONOTONIC recommended)
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t stride = 0;        ///< bytes per row
  PixelFormat pixel_format = PixelFormat::unknown;
  std::uint64_t user_tag = 0;
  std::uint64_t payload_size = 0;  ///< bytes of payload that follow the header
};
static_assert(sizeof(FrameHeader) == 64);

/// @brief Tag type: Publisher<Frame>, Subscriber<Frame>, Pusher<Frame>, Puller<Frame> carry
/// a FrameHeader plus up to TopicOptions::max_payload bytes of payload.
struct Frame {};

}  // namespace icom
