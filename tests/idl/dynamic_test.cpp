// The dynamic codec (idl/dynamic.hpp) against the bytes Cyclone DDS wrote for t::Sample, its
// errors on values and on malformed bodies.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <new>

#include "handwritten_sample.hpp"
#include "test_types.hpp"
#include "test_values.hpp"

// The largest single allocation while `g_watch` is set: a claimed count must not allocate
// for what the bytes cannot hold. A replaced global operator new over malloc, in plain builds
// only: the sanitizers' own operator new is what their runs need (there, a count of
// 0xFFFFFFFF that were allocated for would fail the allocation, ~170 GB, and the test with it).
// GCC's -Wmismatched-new-delete takes the free() in the matching delete for a mismatch.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define IDL_TEST_COUNT_ALLOCATIONS 0
#else
#define IDL_TEST_COUNT_ALLOCATIONS 1
#endif
namespace {
std::atomic<bool> g_watch{false};
std::atomic<std::size_t> g_largest{0};
}  // namespace
#if IDL_TEST_COUNT_ALLOCATIONS
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  if (g_watch.load(std::memory_order_relaxed)) {
    std::size_t seen = g_largest.load(std::memory_order_relaxed);
    while (size > seen && !g_largest.compare_exchange_weak(seen, size)) {
    }
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#endif

namespace {

namespace idl = icom::idl;
using namespace idl_test;

std::string describe_status(const idl::CdrStatus& status) {
  return "error " + std::to_string(static_cast<int>(status.error)) + " at " + std::to_string(status.offset) +
         " path '" + status.path + "'";
}

const idl::TypeInfo& sample_type() {
  return *idl::describe<t::Sample>();
}

idl::CdrStatus read(const std::vector<std::byte>& body, idl::Value& out) {
  return idl::dynamic_read(sample_type(), body, out);
}

void put_u32(std::vector<std::byte>& body, std::size_t at, std::uint32_t value) {
  for (std::size_t i = 0; i < 4; ++i) body[at + i] = static_cast<std::byte>((value >> (8 * i)) & 0xFF);
}

void expect_refused(const std::vector<std::byte>& body, idl::CdrError error, std::size_t offset,
                    const std::string& path) {
  idl::Value out;
  const auto status = read(body, out);
  EXPECT_EQ(status.error, error) << describe_status(status);
  EXPECT_EQ(status.offset, offset) << describe_status(status);
  EXPECT_EQ(status.path, path) << describe_status(status);
}

TEST(IdlDynamic, ReadsTheBytesCycloneWrote) {
  idl::Value value;
  const auto status = read(sample_body(), value);
  ASSERT_TRUE(status) << describe_status(status);
  EXPECT_TRUE(same(value, sample_value())) << text(value) << "\n" << text(sample_value());
}

TEST(IdlDynamic, WritesTheBytesCycloneWrote) {
  std::vector<std::byte> out;
  const auto status = idl::dynamic_write(sample_type(), sample_value(), out);
  ASSERT_TRUE(status) << describe_status(status);
  auto expected = sample_body();
  expected.resize(kBodySize);  // Cyclone's end padding is not part of the value
  EXPECT_EQ(out, expected);
}

TEST(IdlDynamic, MembersLeftOutAreZeroAndOrderIsFree) {
  std::vector<std::byte> out;
  ASSERT_TRUE(idl::dynamic_write(sample_type(), idl::Value{}, out));
  idl::Value zero;
  ASSERT_TRUE(read(out, zero));
  const auto expected_zero = members({
      {"o", vu(0)},
      {"d", vd(0.0)},
      {"name", vs("")},
      {"v", list({})},
      {"b", v(false)},
      {"in", members({{"s", vi(0)}, {"d", vd(0.0)}})},
      {"arr", list({vd(0.0), vd(0.0), vd(0.0)})},
      {"c", vs("RED")},
      {"bs", vs("")},
      {"inners", list({})},
      {"last", vu(0)},
  });
  EXPECT_TRUE(same(zero, expected_zero)) << text(zero);
  // Members in another order, integers for floating point, uint64 for signed and back.
  const auto given = members({{"last", vu(0xBB)},
                              {"d", vi(1)},
                              {"in", members({{"d", vi(-1)}, {"s", vu(3)}})},
                              {"o", vi(0xAA)},
                              {"name", vs("abc")},
                              {"v", list({vu(7), vi(8)})},
                              {"b", v(true)},
                              {"arr", list({vu(1), vi(2), vd(3.0)})},
                              {"c", vs("BLUE")},
                              {"bs", vs("xy")},
                              {"inners", list({members({{"s", vi(5)}, {"d", vd(2.5)}})})}});
  ASSERT_TRUE(idl::dynamic_write(sample_type(), given, out));
  auto expected = sample_body();
  expected.resize(kBodySize);
  EXPECT_EQ(out, expected);
}

struct WriteError {
  idl::Value value;
  idl::CdrError error;
  std::string path;
};

TEST(IdlDynamic, WriteErrorsNameTheMember) {
  const std::vector<WriteError> cases{
      {members({{"nope", vi(1)}}), idl::CdrError::bad_value, "nope"},
      {members({{"in", members({{"zz", vi(1)}})}}), idl::CdrError::bad_value, "in.zz"},
      {members({{"o", vi(1)}, {"o", vi(2)}}), idl::CdrError::bad_value, "o"},
      {members({{"name", vi(3)}}), idl::CdrError::bad_value, "name"},
      {members({{"b", vi(1)}}), idl::CdrError::bad_value, "b"},
      {members({{"in", vi(1)}}), idl::CdrError::bad_value, "in"},
      {members({{"v", vi(1)}}), idl::CdrError::bad_value, "v"},
      {members({{"o", vu(300)}}), idl::CdrError::bad_value, "o"},
      {members({{"o", vi(-1)}}), idl::CdrError::bad_value, "o"},
      {members({{"in", members({{"s", vi(40000)}})}}), idl::CdrError::bad_value, "in.s"},
      {members({{"v", list({vi(1), vd(2.5)})}}), idl::CdrError::bad_value, "v[1]"},
      {members({{"v", list({vu(0x80000000)})}}), idl::CdrError::bad_value, "v[0]"},
      {members({{"d", vs("1.0")}}), idl::CdrError::bad_value, "d"},
      {members({{"c", vs("PURPLE")}}), idl::CdrError::bad_value, "c"},
      {members({{"c", vi(2)}}), idl::CdrError::bad_value, "c"},
      {members({{"arr", list({vd(1), vd(2)})}}), idl::CdrError::bad_value, "arr"},
      {members({{"arr", list({vd(1), vd(2), vd(3), vd(4)})}}), idl::CdrError::bad_value, "arr"},
      {members({{"arr", list({vd(1), vd(1e300), vd(3)})}}), idl::CdrError::bad_value, "arr[1]"},
      {members({{"bs", vs("123456789")}}), idl::CdrError::over_bound, "bs"},
      {members({{"inners", list({members({}), members({}), members({})})}}), idl::CdrError::over_bound,
       "inners"},
      {members({{"inners", list({members({}), members({{"s", vs("x")}})})}}), idl::CdrError::bad_value,
       "inners[1].s"},
      {vi(1), idl::CdrError::bad_value, ""},
  };
  for (const auto& c : cases) {
    std::vector<std::byte> out{std::byte{1}};
    const auto status = idl::dynamic_write(sample_type(), c.value, out);
    EXPECT_EQ(status.error, c.error) << text(c.value) << ": " << describe_status(status);
    EXPECT_EQ(status.path, c.path) << text(c.value) << ": " << describe_status(status);
  }
}

TEST(IdlDynamic, WideRangesAndShapes) {
  const auto& wide = *idl::describe<t::Wide>();
  const auto good = members({
      {"ch", vs("z")},
      {"i8", vi(-128)},
      {"u16", vu(65535)},
      {"u32", vi(4294967295)},
      {"i64", vu(0x7FFFFFFFFFFFFFFF)},
      {"u64", vu(0xFFFFFFFFFFFFFFFF)},
      {"f", vd(0.5)},
      {"grid", list({vi(1), vi(2), vi(3), vi(4), vi(5), vi(6)})},
      {"names", list({vs("ab"), vs("abcd")})},
      {"colors", list({vs("GREEN"), vs("RED")})},
  });
  std::vector<std::byte> out;
  const auto status = idl::dynamic_write(wide, good, out);
  ASSERT_TRUE(status) << describe_status(status);
  idl::Value back;
  ASSERT_TRUE(idl::dynamic_read(wide, out, back));
  // Read back in the kinds dynamic_read gives: uint32 and int64 as written, as their kinds.
  auto expected = good;
  auto& m = std::get<idl::Value::Members>(expected.data);
  m[3].second = vu(4294967295);
  m[4].second = vi(0x7FFFFFFFFFFFFFFF);
  EXPECT_TRUE(same(back, expected)) << text(back);

  const std::vector<WriteError> cases{
      {members({{"u32", vi(-1)}}), idl::CdrError::bad_value, "u32"},
      {members({{"u32", vu(4294967296)}}), idl::CdrError::bad_value, "u32"},
      {members({{"i8", vi(128)}}), idl::CdrError::bad_value, "i8"},
      {members({{"i64", vu(0x8000000000000000)}}), idl::CdrError::bad_value, "i64"},
      {members({{"u64", vi(-1)}}), idl::CdrError::bad_value, "u64"},
      {members({{"ch", vs("ab")}}), idl::CdrError::bad_value, "ch"},
      {members({{"ch", vs("")}}), idl::CdrError::bad_value, "ch"},
      {members({{"f", v(true)}}), idl::CdrError::bad_value, "f"},
      {members({{"grid", list({vi(1)})}}), idl::CdrError::bad_value, "grid"},
      {members({{"grid", list({vi(1), vi(2), vi(3), vd(4.5), vi(5), vi(6)})}}), idl::CdrError::bad_value,
       "grid[1][0]"},
      {members({{"names", list({vs("abcde")})}}), idl::CdrError::over_bound, "names[0]"},
      {members({{"colors", list({vs("RED"), vs("RED"), vs("RED"), vs("RED")})}}), idl::CdrError::over_bound,
       "colors"},
      {members({{"colors", list({vs("RED"), vs("ORANGE")})}}), idl::CdrError::bad_value, "colors[1]"},
  };
  for (const auto& c : cases) {
    const auto refused = idl::dynamic_write(wide, c.value, out);
    EXPECT_EQ(refused.error, c.error) << text(c.value) << ": " << describe_status(refused);
    EXPECT_EQ(refused.path, c.path) << text(c.value) << ": " << describe_status(refused);
  }
}

TEST(IdlDynamic, TruncatedAtEveryLength) {
  const auto body = sample_body();
  for (std::size_t size = 0; size < body.size(); ++size) {
    const std::vector<std::byte> cut(body.begin(), body.begin() + static_cast<std::ptrdiff_t>(size));
    idl::Value out;
    const auto status = read(cut, out);
    if (size >= kBodySize) {
      EXPECT_TRUE(status) << size << ": " << describe_status(status);  // only end padding is missing
      EXPECT_TRUE(same(out, sample_value()));
      continue;
    }
    EXPECT_EQ(status.error, idl::CdrError::truncated) << size << ": " << describe_status(status);
    EXPECT_LE(status.offset, size) << size << ": " << describe_status(status);
    EXPECT_FALSE(status.path.empty()) << size;
  }
  // Where: before the double's alignment, at a string's length, at a count the bytes cannot
  // hold, at an array of primitives, inside a nested struct and one in a sequence.
  expect_refused({body.begin(), body.begin() + 10}, idl::CdrError::truncated, 1, "d");
  expect_refused({body.begin(), body.begin() + 22}, idl::CdrError::truncated, 16, "name");
  expect_refused({body.begin(), body.begin() + 35}, idl::CdrError::truncated, 24, "v");  // 2 longs, 7 bytes
  expect_refused({body.begin(), body.begin() + 45}, idl::CdrError::truncated, 40, "in.d");
  expect_refused({body.begin(), body.begin() + 53}, idl::CdrError::truncated, 48,
                 "arr");  // one block of floats
  expect_refused({body.begin(), body.begin() + 82}, idl::CdrError::truncated, 72, "inners");  // 6 < 10 bytes
  expect_refused({body.begin(), body.begin() + 86}, idl::CdrError::truncated, 78, "inners[0].d");
  expect_refused({body.begin(), body.begin() + 88}, idl::CdrError::truncated, 88, "last");
}

TEST(IdlDynamic, MalformedBodiesAreRefusedWhereTheyAre) {
  auto body = sample_body();
  body[23] = std::byte{'x'};  // "abc" without its NUL
  expect_refused(body, idl::CdrError::bad_string, 16, "name");
  body = sample_body();
  put_u32(body, 16, 0);  // a string length of 0
  expect_refused(body, idl::CdrError::bad_string, 16, "name");
  body = sample_body();
  put_u32(body, 16, 200);  // more than the body holds
  expect_refused(body, idl::CdrError::truncated, 16, "name");
  body = sample_body();
  body[36] = std::byte{2};  // bool 2
  expect_refused(body, idl::CdrError::bad_bool, 36, "b");
  body = sample_body();
  put_u32(body, 60, 7);  // enum 7
  expect_refused(body, idl::CdrError::bad_enum, 60, "c");
  body = sample_body();
  put_u32(body, 64, 10);  // string<8> of 9 characters and its NUL
  expect_refused(body, idl::CdrError::over_bound, 64, "bs");
  body = sample_body();
  put_u32(body, 72, 3);  // sequence<Inner, 2> of 3
  expect_refused(body, idl::CdrError::over_bound, 72, "inners");
  body = sample_body();
  put_u32(body, 72, 0);  // an empty sequence: `last` follows its count directly
  body[76] = std::byte{0x42};
  idl::Value out;
  ASSERT_TRUE(read(body, out));
  EXPECT_TRUE(same(std::get<idl::Value::Members>(out.data)[10].second, vu(0x42)));
}

TEST(IdlDynamic, AHugeCountIsRefusedBeforeAllocating) {
  auto body = sample_body();
  put_u32(body, 24, 0xFFFFFFFF);  // sequence<long> v
  idl::Value out;
  g_largest = 0;
  g_watch = true;
  const auto status = read(body, out);
  g_watch = false;
  EXPECT_EQ(status.error, idl::CdrError::truncated) << describe_status(status);
  EXPECT_EQ(status.offset, 24u);
  EXPECT_EQ(status.path, "v");
  EXPECT_LT(g_largest.load(), 4096u) << "allocated for a count the bytes cannot hold";
  // Just more than the bytes hold (64 left, 17 longs): refused too.
  put_u32(body, 24, 17);
  EXPECT_EQ(read(body, out).error, idl::CdrError::truncated);
  // t::Wide's sequence of strings: each takes at least 5 bytes.
  const auto& wide = *idl::describe<t::Wide>();
  std::vector<std::byte> wide_body;
  ASSERT_TRUE(idl::dynamic_write(wide, idl::Value{}, wide_body));
  // names' count is after ch i8 u16 u32 i64 u64 f grid: 1+1+2+4(at 4)+8(at 8)+8+4+24 = 52.
  ASSERT_EQ(wide_body.size(), 60u);
  put_u32(wide_body, 52, 2);  // 2 strings need 10 bytes, 4 left
  g_largest = 0;
  g_watch = true;
  const auto wide_status = idl::dynamic_read(wide, wide_body, out);
  g_watch = false;
  EXPECT_EQ(wide_status.error, idl::CdrError::truncated) << describe_status(wide_status);
  EXPECT_EQ(wide_status.offset, 52u);
  EXPECT_EQ(wide_status.path, "names");
}

TEST(IdlDynamic, AMultiDimensionalArrayIsRefusedByRow) {
  // long grid[2][3] at 28..52 of t::Wide: rows of primitives are checked as one block each.
  const auto& wide = *idl::describe<t::Wide>();
  std::vector<std::byte> body;
  ASSERT_TRUE(idl::dynamic_write(wide, idl::Value{}, body));
  idl::Value out;
  auto status = idl::dynamic_read(wide, {body.data(), 39}, out);
  EXPECT_EQ(status.error, idl::CdrError::truncated);
  EXPECT_EQ(status.offset, 28u);
  EXPECT_EQ(status.path, "grid[0]");
  status = idl::dynamic_read(wide, {body.data(), 45}, out);
  EXPECT_EQ(status.offset, 40u);
  EXPECT_EQ(status.path, "grid[1]");
}

TEST(IdlDynamic, FloatNaNsKeepTheirBits) {
  // float32 members are doubles in a Value; a signalling NaN (and a NaN's payload) survives
  // reading and writing back, as with the static codec, which copies the bytes.
  auto body = sample_body();
  put_u32(body, 48, 0x7F800001u);  // arr[0]: signalling NaN
  put_u32(body, 52, 0xFFC12345u);  // arr[1]: negative quiet NaN with a payload
  body.resize(kBodySize);
  idl::Value value;
  ASSERT_TRUE(read(body, value));
  std::vector<std::byte> out;
  ASSERT_TRUE(idl::dynamic_write(sample_type(), value, out));
  EXPECT_EQ(out, body);
}

TEST(IdlDynamic, TrailingBytesAreIgnored) {
  auto body = sample_body();
  body.resize(body.size() + 13, std::byte{0x5A});
  idl::Value out;
  ASSERT_TRUE(read(body, out));
  EXPECT_TRUE(same(out, sample_value()));
}

}  // namespace
