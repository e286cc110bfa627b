// The decoder of received samples (icom/src/dds/decode.cpp) on malformed input: the corpus
// of the fuzz target (tests/dds/fuzz/corpus) and systematic mutations of it run through the
// fuzz target's entry point, so the normal suite (and its ASan/UBSan run) covers what the
// fuzzer covers, deterministically.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <vector>

#include "dds/decode.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace d = icom::internal::dds;

std::map<std::string, std::vector<std::uint8_t>> corpus() {
  std::map<std::string, std::vector<std::uint8_t>> files;
  for (const auto& entry : std::filesystem::directory_iterator(DDS_FUZZ_CORPUS)) {
    std::ifstream in(entry.path(), std::ios::binary);
    files[entry.path().filename().string()] = {std::istreambuf_iterator<char>(in), {}};
  }
  return files;
}

std::span<const std::byte> as_bytes(const std::vector<std::uint8_t>& bytes) {
  return {reinterpret_cast<const std::byte*>(bytes.data()), bytes.size()};
}

const std::uint64_t kFrameType = d::type_id("icom::Frame", 0, 0, true, 0);
const d::Expectation kFrames{kFrameType, true, 0, 1u << 20};

TEST(DdsDecode, CorpusVerdicts) {
  const auto files = corpus();
  ASSERT_GE(files.size(), 10u);
  const std::map<std::string, d::DecodeError> envelope_verdicts = {
      {"envelope_ok", d::DecodeError::ok},
      {"envelope_cdr2", d::DecodeError::ok},
      {"envelope_big_endian", d::DecodeError::ok},
      {"envelope_truncated", d::DecodeError::truncated},
      {"envelope_huge_length", d::DecodeError::truncated},
      {"envelope_size_mismatch", d::DecodeError::size_mismatch},
      {"envelope_absurd_dims", d::DecodeError::bad_dimensions},
      {"envelope_bad_format", d::DecodeError::bad_dimensions},
      {"envelope_bad_encoding", d::DecodeError::encoding},
      {"envelope_empty", d::DecodeError::truncated},
      {"envelope_unknown_version", d::DecodeError::version},
      {"envelope_reserved_set", d::DecodeError::version},
      {"envelope_bad_flags", d::DecodeError::type_mismatch},
      {"envelope_v1_layout", d::DecodeError::version},
  };
  for (const auto& [name, verdict] : envelope_verdicts) {
    ASSERT_TRUE(files.count(name)) << name;
    d::Envelope envelope;
    EXPECT_EQ(d::decode_envelope(as_bytes(files.at(name)), kFrames, envelope), verdict) << name;
  }
  d::Envelope envelope;
  for (const char* name : {"envelope_ok", "envelope_cdr2", "envelope_big_endian"}) {
    ASSERT_EQ(d::decode_envelope(as_bytes(files.at(name)), kFrames, envelope), d::DecodeError::ok) << name;
    EXPECT_EQ(envelope.data_size, 16u) << name;
    EXPECT_EQ(envelope.data[15], std::byte{15}) << name;
    EXPECT_EQ(envelope.header.width, 4u) << name;
    EXPECT_EQ(envelope.header.user_tag, 7u) << name;
    EXPECT_EQ(envelope.publish_time_ns, 2) << name;
  }
  ASSERT_EQ(d::decode_envelope(as_bytes(files.at("envelope_ok")), kFrames, envelope), d::DecodeError::ok);
  // The same bytes as a struct topic, or as another type: refused.
  EXPECT_EQ(d::decode_envelope(as_bytes(files.at("envelope_ok")), d::Expectation{kFrameType, false, 16, 0},
                               envelope),
            d::DecodeError::type_mismatch);
  EXPECT_EQ(d::decode_envelope(as_bytes(files.at("envelope_ok")),
                               d::Expectation{kFrameType + 1, true, 0, 1u << 20}, envelope),
            d::DecodeError::type_mismatch);
  EXPECT_EQ(
      d::decode_envelope(as_bytes(files.at("envelope_ok")), d::Expectation{kFrameType, true, 0, 8}, envelope),
      d::DecodeError::too_large);

  const std::map<std::string, d::DecodeError> image_verdicts = {
      {"ros_ok", d::DecodeError::ok},
      {"ros_no_nul", d::DecodeError::bad_string},
      {"ros_step_mismatch", d::DecodeError::bad_dimensions},
      {"ros_huge_string", d::DecodeError::bad_string},
  };
  for (const auto& [name, verdict] : image_verdicts) {
    ASSERT_TRUE(files.count(name)) << name;
    d::RosImage image;
    EXPECT_EQ(d::decode_ros_image(as_bytes(files.at(name)), 1u << 20, image), verdict) << name;
  }
  d::RosImage image;
  ASSERT_EQ(d::decode_ros_image(as_bytes(files.at("ros_ok")), 1u << 20, image), d::DecodeError::ok);
  EXPECT_EQ(image.frame_id, "cam");
  EXPECT_EQ(image.encoding, "rgb8");
  EXPECT_EQ(d::frame_header_of(image).pixel_format, icom::PixelFormat::rgb8);
}

// Every truncation, every byte flipped, every 32-bit word set to a huge length.
TEST(DdsDecode, FuzzEntryOverMutatedCorpus) {
  std::size_t runs = 0;
  for (const auto& [name, original] : corpus()) {
    for (std::size_t cut = 0; cut <= original.size(); ++cut) {
      std::vector<std::uint8_t> truncated(original.begin(),
                                          original.begin() + static_cast<std::ptrdiff_t>(cut));
      LLVMFuzzerTestOneInput(truncated.data(), truncated.size());
      ++runs;
    }
    for (std::size_t i = 0; i < original.size(); ++i) {
      auto flipped = original;
      flipped[i] ^= 0xff;
      LLVMFuzzerTestOneInput(flipped.data(), flipped.size());
      ++runs;
    }
    for (std::size_t i = 0; i + 4 <= original.size(); ++i) {
      for (const std::uint32_t value : {0xffffffffu, 0x7fffffffu, 0x00010001u}) {
        auto patched = original;
        std::memcpy(patched.data() + i, &value, sizeof value);
        LLVMFuzzerTestOneInput(patched.data(), patched.size());
        ++runs;
      }
    }
  }
  EXPECT_GT(runs, 1000u);
}

// An envelope as a peer of either byte order writes it (XCDR1 or XCDR2: the same layout),
// written here from the table in icom/idl/icom_dds.idl, independently of encode_fixed(): the
// fixed block is little-endian in every case, only data's length follows the CDR byte order.
std::vector<std::uint8_t> encode_envelope(bool big_endian, bool xcdr2, const d::Envelope& e,
                                          const std::vector<std::uint8_t>& data) {
  std::vector<std::uint8_t> out = {0, static_cast<std::uint8_t>((xcdr2 ? 6 : 0) + (big_endian ? 0 : 1)), 0,
                                   0};
  auto put = [&](auto value, bool big) {
    std::uint8_t raw[sizeof value];
    std::memcpy(raw, &value, sizeof value);
    if (big) std::reverse(raw, raw + sizeof value);
    out.insert(out.end(), raw, raw + sizeof value);
  };
  auto le = [&](auto value) { put(value, false); };
  le(d::kEnvelopeVersion), le(e.flags), le(std::uint16_t{0});
  le(static_cast<std::uint32_t>(e.header.pixel_format));
  le(e.type_id), le(e.seq), le(e.publish_time_ns), le(e.correlation), le(e.origin), le(e.target);
  le(e.header.sequence), le(e.header.timestamp_ns), le(e.header.user_tag), le(e.header.payload_size);
  le(e.header.width), le(e.header.height), le(e.header.stride);
  EXPECT_EQ(out.size(), 4 + d::kEnvelopeFixed);
  put(static_cast<std::uint32_t>(data.size()), big_endian);
  out.insert(out.end(), data.begin(), data.end());
  while (out.size() % 4 != 0) out.push_back(0);
  return out;
}

d::Envelope test_envelope(std::size_t payload_size) {
  d::Envelope sent;
  sent.type_id = kFrameType;
  sent.seq = 0x0102030405060708;
  sent.publish_time_ns = -77;
  sent.correlation = 9;
  sent.origin = 0xabcdef;
  sent.target = 0x1122334455667788;
  sent.header.sequence = 42;
  sent.header.timestamp_ns = -1234567;
  sent.header.user_tag = 0x55aa;
  sent.header.width = 3;
  sent.header.height = 2;
  sent.header.stride = 3;
  sent.header.pixel_format = icom::PixelFormat::gray8;
  sent.header.payload_size = payload_size;
  sent.flags = d::kFlagFrame;
  return sent;
}

// What the writer puts into icom_dds::Envelope2::fields is the documented layout.
TEST(DdsDecode, EncodeFixedWritesTheDocumentedLayout) {
  const std::vector<std::uint8_t> data = {1, 2, 3, 4, 5, 6, 7};
  const d::Envelope sent = test_envelope(data.size());
  const auto expected = encode_envelope(false, false, sent, data);
  std::array<std::uint8_t, d::kEnvelopeFixed> fields;
  fields.fill(0xee);
  d::encode_fixed(sent, fields);
  EXPECT_TRUE(std::equal(fields.begin(), fields.end(), expected.begin() + 4));
  // A struct: no frame flag, the frame fields as given (zero).
  d::Envelope plain;
  plain.type_id = 5;
  d::encode_fixed(plain, fields);
  EXPECT_EQ(fields[0], d::kEnvelopeVersion);
  EXPECT_EQ(fields[1], 0);
  EXPECT_EQ(std::count(fields.begin() + 1, fields.end(), 0),
            static_cast<std::ptrdiff_t>(d::kEnvelopeFixed - 2));
}

// Either byte order and either encoding must give the same fields, and the same verdict on
// every truncation and every length.
TEST(DdsDecode, BothByteOrdersAndEncodingsDecodeAlike) {
  const std::vector<std::uint8_t> data = {1, 2, 3, 4, 5, 6, 7};
  const d::Envelope sent = test_envelope(data.size());
  std::vector<std::vector<std::uint8_t>> encodings;
  for (const bool big : {false, true})
    for (const bool xcdr2 : {false, true}) encodings.push_back(encode_envelope(big, xcdr2, sent, data));
  for (const auto& bytes : encodings) {
    d::Envelope got;
    ASSERT_EQ(d::decode_envelope(as_bytes(bytes), kFrames, got), d::DecodeError::ok);
    EXPECT_EQ(got.type_id, sent.type_id);
    EXPECT_EQ(got.seq, sent.seq);
    EXPECT_EQ(got.publish_time_ns, sent.publish_time_ns);
    EXPECT_EQ(got.correlation, sent.correlation);
    EXPECT_EQ(got.origin, sent.origin);
    EXPECT_EQ(got.target, sent.target);
    EXPECT_EQ(got.header.sequence, sent.header.sequence);
    EXPECT_EQ(got.header.timestamp_ns, sent.header.timestamp_ns);
    EXPECT_EQ(got.header.user_tag, sent.header.user_tag);
    EXPECT_EQ(got.header.payload_size, sent.header.payload_size);
    EXPECT_EQ(got.header.width, sent.header.width);
    EXPECT_EQ(got.header.height, sent.header.height);
    EXPECT_EQ(got.header.stride, sent.header.stride);
    EXPECT_EQ(got.header.pixel_format, sent.header.pixel_format);
    EXPECT_EQ(got.flags, sent.flags);
    ASSERT_EQ(got.data_size, data.size());
    EXPECT_EQ(std::memcmp(got.data, data.data(), data.size()), 0);
  }
  const std::size_t size = 4 + d::kEnvelopeFixed + 4 + data.size();  // without the padding after the data
  for (std::size_t cut = 0; cut < size; ++cut) {
    d::Envelope got;
    const auto little = d::decode_envelope(as_bytes(encodings[0]).first(cut), kFrames, got);
    const auto big = d::decode_envelope(as_bytes(encodings[2]).first(cut), kFrames, got);
    EXPECT_EQ(little, big) << "cut at " << cut;
    EXPECT_EQ(little, d::DecodeError::truncated) << "cut at " << cut;
  }
  const std::size_t length_at = 4 + d::kEnvelopeFixed;
  for (const std::uint32_t length : {0u, 6u, 8u, 11u, 12u, 0xffffffffu}) {
    auto little = encodings[0], big = encodings[2];
    std::memcpy(little.data() + length_at, &length, 4);
    const std::uint32_t swapped = __builtin_bswap32(length);
    std::memcpy(big.data() + length_at, &swapped, 4);
    d::Envelope got;
    const auto verdict = d::decode_envelope(as_bytes(little), kFrames, got);
    EXPECT_EQ(verdict, d::decode_envelope(as_bytes(big), kFrames, got)) << "length " << length;
    EXPECT_NE(verdict, d::DecodeError::ok) << "length " << length;  // 7 is the only right one
  }
  // Every version byte but ours, and any reserved bit, is refused before anything else is read.
  for (unsigned version = 0; version < 256; ++version) {
    if (version == d::kEnvelopeVersion) continue;
    auto bytes = encodings[1];
    bytes[4] = static_cast<std::uint8_t>(version);
    d::Envelope got;
    EXPECT_EQ(d::decode_envelope(as_bytes(bytes), kFrames, got), d::DecodeError::version) << version;
  }
  for (const std::size_t reserved : {6u, 7u}) {
    auto bytes = encodings[3];
    bytes[reserved] = 0x80;
    d::Envelope got;
    EXPECT_EQ(d::decode_envelope(as_bytes(bytes), kFrames, got), d::DecodeError::version) << reserved;
  }
}

TEST(DdsDecode, FrameChecks) {
  icom::FrameHeader header{};
  header.width = 640;
  header.height = 480;
  header.pixel_format = icom::PixelFormat::rgb8;
  header.payload_size = 640 * 480 * 3;
  EXPECT_EQ(d::check_frame(header, 640 * 480 * 3, 1u << 20), d::DecodeError::ok);
  EXPECT_EQ(d::check_frame(header, 640 * 480 * 3, 1000), d::DecodeError::too_large);
  header.stride = 100;  // below 640 * 3
  EXPECT_EQ(d::check_frame(header, 640 * 480 * 3, 1u << 20), d::DecodeError::bad_dimensions);
  header.stride = 0;
  header.payload_size = 10;
  EXPECT_EQ(d::check_frame(header, 10, 1u << 20), d::DecodeError::bad_dimensions);
  EXPECT_EQ(d::check_frame(header, 11, 1u << 20), d::DecodeError::size_mismatch);
  icom::FrameHeader blob{};  // no dimensions: any payload
  blob.payload_size = 123;
  EXPECT_EQ(d::check_frame(blob, 123, 1u << 20), d::DecodeError::ok);
}

}  // namespace
