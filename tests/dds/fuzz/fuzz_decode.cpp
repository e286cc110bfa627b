// libFuzzer target for the decoding of samples received over DDS (icom/src/dds/decode.cpp):
// every byte string must be either decoded into something consistent or refused; never a
// crash, an out-of-bounds read or undefined behaviour.
//
// Built with clang (-fsanitize=fuzzer,address,undefined) as dds_fuzz_decode when clang is
// installed; run: build/tests/dds/fuzz/dds_fuzz_decode tests/dds/fuzz/corpus -max_total_time=60
// The same entry point runs in the normal test suite over the corpus (decode_test.cpp).

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "dds/decode.hpp"

namespace {

namespace d = icom::internal::dds;

void check_envelope(std::span<const std::byte> bytes, const d::Expectation& expect) {
  d::Envelope envelope;
  if (d::decode_envelope(bytes, expect, envelope) != d::DecodeError::ok) return;
  // Accepted: everything must be within the bytes and consistent with the expectation.
  const auto* begin = bytes.data();
  const auto* end = bytes.data() + bytes.size();
  if (envelope.data_size != 0 && (envelope.data < begin || envelope.data + envelope.data_size > end))
    std::abort();
  if (envelope.type_id != expect.type_id) std::abort();
  if (expect.frame) {
    if (envelope.header.payload_size != envelope.data_size || envelope.data_size > expect.max_payload)
      std::abort();
    if (d::check_frame(envelope.header, envelope.data_size, expect.max_payload) != d::DecodeError::ok)
      std::abort();
  } else if (envelope.data_size != expect.message_size) {
    std::abort();
  }
  volatile std::uint8_t sink = 0;
  for (std::size_t i = 0; i < envelope.data_size; i += 4096)
    sink = sink ^ std::to_integer<std::uint8_t>(envelope.data[i]);
}

void check_image(std::span<const std::byte> bytes, std::size_t max_payload) {
  d::RosImage image;
  if (d::decode_ros_image(bytes, max_payload, image) != d::DecodeError::ok) return;
  const auto* begin = reinterpret_cast<const char*>(bytes.data());
  const auto* end = begin + bytes.size();
  if (image.data_size > max_payload) std::abort();
  if (static_cast<std::uint64_t>(image.step) * image.height != image.data_size) std::abort();
  if (image.encoding.size() != 0 &&
      (image.encoding.data() < begin || image.encoding.data() + image.encoding.size() > end))
    std::abort();
  if (image.frame_id.size() != 0 &&
      (image.frame_id.data() < begin || image.frame_id.data() + image.frame_id.size() > end))
    std::abort();
  const icom::FrameHeader header = d::frame_header_of(image);
  if (header.payload_size != image.data_size) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  const std::uint64_t frame_type = d::type_id("icom::Frame", 0, 0, true, 0);
  const std::uint64_t struct_type = d::type_id("test::Pose", 32, 0, false, 0);
  check_envelope(bytes, d::Expectation{frame_type, true, 0, 1u << 20});
  check_envelope(bytes, d::Expectation{struct_type, false, 32, 0});
  // A type id read from the input itself, so the fuzzer gets past the identity check.
  // (Envelope2: bytes 8-15 of the fixed block, after the 4-byte encapsulation header.)
  if (size >= 20) {
    std::uint64_t type = 0;
    std::memcpy(&type, data + 12, sizeof type);
    check_envelope(bytes, d::Expectation{type, true, 0, 1u << 16});
    check_envelope(bytes, d::Expectation{type, false, 24, 0});
  }
  check_image(bytes, 1u << 20);
  return 0;
}
