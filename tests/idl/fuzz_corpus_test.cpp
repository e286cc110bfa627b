// The fuzz target's entry point (fuzz/fuzz_idl.cpp) over its seed corpus and systematic
// mutations of it, so that the normal suite (and its ASan/UBSan and TSan runs) covers what the
// fuzzer covers, deterministically.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <vector>

#include "handwritten_sample.hpp"
#include "test_values.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace idl = icom::idl;

std::map<std::string, std::vector<std::uint8_t>> corpus() {
  std::map<std::string, std::vector<std::uint8_t>> files;
  for (const auto& entry : std::filesystem::directory_iterator(IDL_FUZZ_CORPUS)) {
    std::ifstream in(entry.path(), std::ios::binary);
    files[entry.path().filename().string()] = {std::istreambuf_iterator<char>(in), {}};
  }
  return files;
}

TEST(IdlFuzzCorpus, SeedsAreValidBodiesOfTheirTypes) {
  const auto files = corpus();
  ASSERT_EQ(files.size(), 4u);
  // The Cyclone vector seeds t::Sample (type 0): the research's 96 bytes less the header.
  const auto& seed = files.at("sample_cyclone_xcdr1");
  ASSERT_EQ(seed.size(), 1 + idl_test::kSampleXcdr1.size() - idl_test::kHeaderSize);
  EXPECT_EQ(seed[0], 0);
  EXPECT_TRUE(std::equal(seed.begin() + 1, seed.end(), idl_test::kSampleXcdr1.begin() + 4));
  const std::map<std::string, std::string> types{{"sample_cyclone_xcdr1", "t::Sample"},
                                                 {"inner", "t::Inner"},
                                                 {"wide", "t::Wide"},
                                                 {"point", "pkg::msg::Point"}};
  for (const auto& [name, bytes] : files) {
    const auto type = idl::find_type(types.at(name));
    ASSERT_TRUE(type) << name;
    idl::Value value;
    const std::span<const std::byte> body(reinterpret_cast<const std::byte*>(bytes.data()) + 1,
                                          bytes.size() - 1);
    const auto status = idl::dynamic_read(*type, body, value);
    EXPECT_TRUE(status) << name << ": error " << static_cast<int>(status.error) << " at " << status.offset
                        << " " << status.path;
  }
}

TEST(IdlFuzzCorpus, EntryOverMutatedCorpus) {
  std::size_t runs = 0;
  for (const auto& [name, original] : corpus()) {
    for (std::size_t cut = 0; cut <= original.size(); ++cut) {
      std::vector<std::uint8_t> truncated(original.begin(),
                                          original.begin() + static_cast<std::ptrdiff_t>(cut));
      LLVMFuzzerTestOneInput(truncated.data(), truncated.size());
      ++runs;
    }
    for (std::size_t at = 0; at < original.size(); ++at) {
      for (int byte : {0x00, 0x01, 0x02, 0x07, 0x7F, 0x80, 0xFF}) {
        auto mutated = original;
        mutated[at] = static_cast<std::uint8_t>(byte);
        LLVMFuzzerTestOneInput(mutated.data(), mutated.size());
        ++runs;
      }
    }
    // Every type reads every seed's body.
    for (std::uint8_t type = 0; type < 8; ++type) {
      auto retyped = original;
      retyped[0] = type;
      LLVMFuzzerTestOneInput(retyped.data(), retyped.size());
      ++runs;
    }
  }
  EXPECT_GT(runs, 1000u);
}

}  // namespace
