// The decoder of received samples (icom/src/dds_decode.cpp) on malformed input: the corpus
// of the fuzz target (tests/dds/fuzz/corpus) and systematic mutations of it run through the
// fuzz target's entry point, so the normal suite (and its ASan/UBSan run) covers what the
// fuzzer covers, deterministically.

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <vector>

#include "dds_decode.hpp"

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
      {"envelope_truncated", d::DecodeError::truncated},
      {"envelope_huge_length", d::DecodeError::truncated},
      {"envelope_size_mismatch", d::DecodeError::size_mismatch},
      {"envelope_absurd_dims", d::DecodeError::bad_dimensions},
      {"envelope_bad_format", d::DecodeError::bad_dimensions},
      {"envelope_bad_encoding", d::DecodeError::encoding},
      {"envelope_empty", d::DecodeError::truncated},
  };
  for (const auto& [name, verdict] : envelope_verdicts) {
    ASSERT_TRUE(files.count(name)) << name;
    d::Envelope envelope;
    EXPECT_EQ(d::decode_envelope(as_bytes(files.at(name)), kFrames, envelope), verdict) << name;
  }
  d::Envelope envelope;
  ASSERT_EQ(d::decode_envelope(as_bytes(files.at("envelope_ok")), kFrames, envelope), d::DecodeError::ok);
  EXPECT_EQ(envelope.data_size, 16u);
  EXPECT_EQ(envelope.header.width, 4u);
  // The same bytes as a struct topic, or as another type: refused.
  EXPECT_EQ(d::decode_envelope(as_bytes(files.at("envelope_ok")), d::Expectation{kFrameType, false, 16, 0}, envelope),
            d::DecodeError::type_mismatch);
  EXPECT_EQ(d::decode_envelope(as_bytes(files.at("envelope_ok")), d::Expectation{kFrameType + 1, true, 0, 1u << 20}, envelope),
            d::DecodeError::type_mismatch);
  EXPECT_EQ(d::decode_envelope(as_bytes(files.at("envelope_ok")), d::Expectation{kFrameType, true, 0, 8}, envelope),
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
      std::vector<std::uint8_t> truncated(original.begin(), original.begin() + static_cast<std::ptrdiff_t>(cut));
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
