// The static codec (cdr_read/cdr_write<T>, idl/cdr.hpp) and the dynamic one (idl/dynamic.hpp)
// agree both ways: the same bytes for the same value, the same verdict (error, offset, member)
// on every malformed body. Compiled in once the static codec's templates exist.

#include <gtest/gtest.h>

#include "handwritten_sample.hpp"
#include "test_types.hpp"
#include "test_values.hpp"

namespace {

namespace idl = icom::idl;
using namespace idl_test;

std::string describe_status(const idl::CdrStatus& status) {
  return "error " + std::to_string(static_cast<int>(status.error)) + " at " + std::to_string(status.offset) +
         " path '" + status.path + "'";
}

template <class T>
std::vector<std::byte> static_write(const T& value) {
  std::vector<std::byte> out(idl::cdr_size(value));
  std::size_t written = 0;
  const auto status = idl::cdr_write(value, out, written);
  EXPECT_TRUE(status) << describe_status(status);
  EXPECT_EQ(written, out.size());
  return out;
}

// static write -> dynamic read -> dynamic write: the same bytes; and static read of them gives
// the value back.
template <class T>
void expect_agreement(const T& value, const std::string& what) {
  const auto bytes = static_write(value);
  idl::Value dynamic;
  const auto read = idl::dynamic_read(*idl::describe<T>(), bytes, dynamic);
  ASSERT_TRUE(read) << what << ": " << describe_status(read);
  std::vector<std::byte> again;
  const auto written = idl::dynamic_write(*idl::describe<T>(), dynamic, again);
  ASSERT_TRUE(written) << what << ": " << describe_status(written);
  EXPECT_EQ(again, bytes) << what;
  T back{};
  ASSERT_TRUE(idl::cdr_read(again, back)) << what;
  EXPECT_TRUE(back == value) << what;
}

t::Sample long_sample() {
  t::Sample s;
  s.o = 1;
  s.d = -3.25;
  s.name = std::string(10000, 'n');
  for (int i = 0; i < 5000; ++i) s.v.push_back(i * 7 - 1000);
  s.b = true;
  s.in = {-7, 1e300};
  s.arr = {-1.5f, 0.0f, 3.0e38f};
  s.c = t::Color::GREEN;
  s.bs = "abc";
  s.inners = {{1, 2.0}};
  s.last = 255;
  return s;
}

t::Sample bounded_full_sample() {
  t::Sample s;
  s.name = "x";
  s.bs = "12345678";                       // string<8>: full
  s.inners = {{1, 0.5}, {-32768, -0.25}};  // sequence<Inner, 2>: full
  s.v = {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()};
  return s;
}

TEST(IdlAgreement, StaticCodecReadsAndWritesTheCycloneVector) {
  t::Sample s;
  ASSERT_TRUE(idl::cdr_read(sample_body(), s));
  t::Sample expected;
  expected.o = 0xAA;
  expected.d = 1.0;
  expected.name = "abc";
  expected.v = {7, 8};
  expected.b = true;
  expected.in = {3, -1.0};
  expected.arr = {1.0f, 2.0f, 3.0f};
  expected.c = t::Color::BLUE;
  expected.bs = "xy";
  expected.inners = {{5, 2.5}};
  expected.last = 0xBB;
  EXPECT_TRUE(s == expected);
  auto body = sample_body();
  body.resize(kBodySize);
  EXPECT_EQ(static_write(s), body);
}

TEST(IdlAgreement, BothWaysOnSampleValues) {
  expect_agreement(t::Sample{}, "empty");
  expect_agreement(long_sample(), "long");
  expect_agreement(bounded_full_sample(), "bounded-full");
  t::Wide w;
  w.ch = 'q';
  w.i8 = -128;
  w.u16 = 65535;
  w.u32 = 0xFFFFFFFF;
  w.i64 = std::numeric_limits<std::int64_t>::min();
  w.u64 = std::numeric_limits<std::uint64_t>::max();
  w.f = -0.0f;
  w.grid = {{{1, 2, 3}, {4, 5, 6}}};
  w.names = {"", "abcd", "z"};
  w.colors = {t::Color::BLUE, t::Color::RED, t::Color::GREEN};
  expect_agreement(t::Wide{}, "empty wide");
  expect_agreement(w, "wide");
  expect_agreement(pkg::msg::Point{1.5, -2.0}, "point");
}

TEST(IdlAgreement, SameVerdictOnEveryTruncationAndByteChange) {
  const auto body = sample_body();
  const auto& type = *idl::describe<t::Sample>();
  std::size_t refused = 0;
  auto compare = [&](const std::vector<std::byte>& bytes, const std::string& what) {
    t::Sample s;
    const auto by_static = idl::cdr_read(bytes, s);
    idl::Value value;
    const auto by_dynamic = idl::dynamic_read(type, bytes, value);
    EXPECT_EQ(by_static.error, by_dynamic.error) << what << ": " << describe_status(by_dynamic);
    EXPECT_EQ(by_static.offset, by_dynamic.offset) << what << ": " << describe_status(by_dynamic);
    EXPECT_EQ(by_static.path, by_dynamic.path) << what << ": " << describe_status(by_dynamic);
    if (!by_static) ++refused;
  };
  for (std::size_t size = 0; size <= body.size(); ++size)
    compare({body.begin(), body.begin() + static_cast<std::ptrdiff_t>(size)},
            "cut at " + std::to_string(size));
  for (std::size_t at = 0; at < body.size(); ++at)
    for (int byte : {0x00, 0x01, 0x02, 0x03, 0x07, 0x09, 0x7F, 0xFF}) {
      auto changed = body;
      changed[at] = static_cast<std::byte>(byte);
      compare(changed, "byte " + std::to_string(at) + " = " + std::to_string(byte));
    }
  EXPECT_GT(refused, 100u);
}

}  // namespace
