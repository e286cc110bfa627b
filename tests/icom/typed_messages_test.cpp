// Generated (IDL) types with strings and sequences on inproc and shm, every pattern: the
// object itself handed over on inproc, CDR in the slot on shm; the XCDR1 codec against the
// bytes Cyclone DDS 0.10.2 writes; refusal of malformed CDR found in a slot.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "../idl/handwritten_sample.hpp"
#include "../idl/test_values.hpp"
#include "test_support.hpp"

namespace {

using namespace std::chrono_literals;
using icom_test::unique_system;

// The research vector (tests/idl/test_values.hpp): t::Sample written by plain Cyclone, XCDR1.
// Its body (after the 4-byte header) is 89 bytes and 3 bytes of padding (the options say 3).
constexpr const auto& kCycloneSample = idl_test::kSampleXcdr1;

t::Sample cyclone_value() {
  t::Sample s;
  s.o = 0xAA;
  s.d = 1.0;
  s.name = "abc";
  s.v = {7, 8};
  s.b = true;
  s.in = {3, -1.0};
  s.arr = {1, 2, 3};
  s.c = t::Color::BLUE;
  s.bs = "xy";
  s.inners = {{5, 2.5}};
  s.last = 0xBB;
  return s;
}

std::span<const std::byte> body_of(const std::array<std::uint8_t, 96>& cdr) {
  return std::as_bytes(std::span(cdr)).subspan(4);
}

TEST(CdrCodec, WritesTheBytesCycloneWrites) {
  const t::Sample value = cyclone_value();
  ASSERT_EQ(icom::idl::cdr_size(value), 89u);
  std::vector<std::byte> out(89);
  std::size_t written = 0;
  ASSERT_TRUE(icom::idl::cdr_write(value, out, written));
  EXPECT_EQ(written, 89u);
  EXPECT_EQ(0, std::memcmp(out.data(), body_of(kCycloneSample).data(), 89));
}

TEST(CdrCodec, ReadsWhatCycloneWritesPaddingIncluded) {
  t::Sample read;
  ASSERT_TRUE(icom::idl::cdr_read(body_of(kCycloneSample), read));
  EXPECT_EQ(read, cyclone_value());
}

TEST(CdrCodec, RefusesEveryTruncation) {
  for (std::size_t length = 0; length < 89; ++length) {
    t::Sample read;
    const auto status = icom::idl::cdr_read(body_of(kCycloneSample).first(length), read);
    EXPECT_FALSE(status) << "accepted " << length << " of 89 bytes";
  }
}

TEST(CdrCodec, NamesTheMemberAboveItsBound) {
  t::Sample value = cyclone_value();
  value.bs = "123456789";  // string<8>
  std::vector<std::byte> out(200);
  std::size_t written = 0;
  auto status = icom::idl::cdr_write(value, out, written);
  EXPECT_EQ(status.error, icom::idl::CdrError::over_bound);
  EXPECT_EQ(status.path, "bs");
  value.bs = "12345678";
  value.inners.resize(3);  // sequence<Inner, 2>
  status = icom::idl::cdr_write(value, out, written);
  EXPECT_EQ(status.error, icom::idl::CdrError::over_bound);
  EXPECT_EQ(status.path, "inners");
}

TEST(CdrCodec, AHugeCountIsRefusedBeforeAnythingIsAllocated) {
  auto bytes = std::vector<std::uint8_t>(kCycloneSample.begin() + 4, kCycloneSample.end());
  // v's count (offset 24 of the body) claims 0xFFFFFFF0 elements.
  bytes[24] = 0xF0, bytes[25] = 0xFF, bytes[26] = 0xFF, bytes[27] = 0xFF;
  t::Sample read;
  const auto status = icom::idl::cdr_read(std::as_bytes(std::span(bytes)), read);
  EXPECT_EQ(status.error, icom::idl::CdrError::truncated);
  EXPECT_EQ(status.path, "v");
  EXPECT_EQ(status.offset, 24u);
}

TEST(CdrCodec, RefusesBadBoolsEnumsAndStrings) {
  auto patched = [](std::size_t at, std::uint8_t value) {
    auto bytes = std::vector<std::uint8_t>(kCycloneSample.begin() + 4, kCycloneSample.end());
    bytes[at] = value;
    t::Sample read;
    return icom::idl::cdr_read(std::as_bytes(std::span(bytes)), read);
  };
  EXPECT_EQ(patched(36, 2).error, icom::idl::CdrError::bad_bool);      // b
  EXPECT_EQ(patched(60, 7).error, icom::idl::CdrError::bad_enum);      // c
  EXPECT_EQ(patched(23, 'x').error, icom::idl::CdrError::bad_string);  // name's NUL
  EXPECT_EQ(patched(16, 0).error, icom::idl::CdrError::bad_string);    // name's length 0
}

// The check transports make on receipt gives cdr_read's verdict, without decoding: for every
// truncation and every value of every byte of the Cyclone vector.
TEST(CdrCodec, ValidateGivesReadsVerdictWithoutDecoding) {
  const auto body = body_of(kCycloneSample);
  const auto same = [](std::span<const std::byte> bytes) {
    t::Sample read;
    const auto decoded = icom::idl::cdr_read(bytes, read);
    const auto checked = icom::idl::cdr_validate<t::Sample>(bytes);
    return decoded.error == checked.error && decoded.offset == checked.offset && decoded.path == checked.path;
  };
  for (std::size_t length = 0; length <= body.size(); ++length) EXPECT_TRUE(same(body.first(length))) << length;
  std::vector<std::byte> bytes(body.begin(), body.end());
  for (std::size_t at = 0; at < bytes.size(); ++at) {
    const std::byte kept = bytes[at];
    for (int value : {0x00, 0x01, 0x02, 0x7f, 0x80, 0xff}) {
      bytes[at] = static_cast<std::byte>(value);
      EXPECT_TRUE(same(bytes)) << "byte " << at << " = " << value;
    }
    bytes[at] = kept;
  }
}

// ---- transports ----

t::Sample value_with(std::size_t text, std::size_t count, std::uint8_t seed) {
  t::Sample s;
  s.o = seed;
  s.d = seed * 0.5;
  s.name.assign(text, static_cast<char>('a' + seed % 26));
  for (std::size_t i = 0; i < count; ++i) s.v.push_back(static_cast<std::int32_t>(i * 7 + seed));
  s.b = seed % 2 == 1;
  s.in = {static_cast<std::int16_t>(seed), -2.5};
  s.arr = {1.5f, 2.5f, static_cast<float>(seed)};
  s.c = t::Color::GREEN;
  s.bs = std::string(8, 'z');  // bounded-full
  s.inners = {{1, 1.0}, {2, 2.0}};
  s.last = 0x5A;
  return s;
}

icom::TopicOptions topic(const std::string& name, icom::Transport transport) {
  icom::TopicOptions options;
  options.name = name;
  options.transport = transport;
  options.max_payload = 2u << 20;
  return options;
}

class Typed : public ::testing::TestWithParam<icom::Transport> {};

TEST_P(Typed, PubSubCarriesEmptyLongAndBoundedFullValues) {
  icom::Domain domain(unique_system("typed-ps"));
  auto sub = domain.subscriber<t::Sample>(topic("samples", GetParam()));
  auto pub = domain.publisher<t::Sample>(topic("samples", GetParam()));
  const std::vector<t::Sample> values = {t::Sample{}, value_with(1u << 20, 1000, 3), value_with(5, 0, 4)};
  for (const auto& value : values) {
    ASSERT_TRUE(pub.publish(value));
    auto sample = sub.receive(2s);
    ASSERT_TRUE(sample) << sample.error().message();
    EXPECT_EQ(**sample, value);
  }
  EXPECT_EQ(sub.statistics().dropped, 0u);
}

TEST_P(Typed, LoansAreFilledAndPublished) {
  icom::Domain domain(unique_system("typed-loan"));
  auto pull = domain.puller<t::Sample>(topic("work", GetParam()));
  auto push = domain.pusher<t::Sample>(topic("work", GetParam()));
  for (std::uint8_t i = 0; i < 20; ++i) {  // more than the slots: objects in slots are replaced
    auto loan = push.loan();
    ASSERT_TRUE(loan);
    EXPECT_EQ(**loan, t::Sample{});  // a fresh value, whatever the slot held before
    **loan = value_with(i * 10u, i, i);
    ASSERT_TRUE(push.publish(std::move(*loan)));
    auto sample = pull.receive(2s);
    ASSERT_TRUE(sample);
    EXPECT_EQ(**sample, value_with(i * 10u, i, i));
  }
}

TEST_P(Typed, TooLargeAndAboveItsBoundAreRefusedAtTheWriter) {
  icom::Domain domain(unique_system("typed-big"));
  auto options = topic("big", GetParam());
  options.max_payload = 1024;
  auto sub = domain.subscriber<t::Sample>(options);
  auto pub = domain.publisher<t::Sample>(options);
  t::Sample value = value_with(10, 0, 1);
  value.bs = "123456789";               // string<8>
  auto published = pub.publish(value);  // bounds hold on every transport, inproc too
  ASSERT_FALSE(published);
  EXPECT_EQ(published.error(), icom::Errc::too_large);
  auto loan = pub.loan();
  ASSERT_TRUE(loan);
  **loan = value;
  published = pub.publish(std::move(*loan));
  ASSERT_FALSE(published);
  EXPECT_EQ(published.error(), icom::Errc::too_large);
  if (GetParam() == icom::Transport::shm) {  // inproc carries objects: max_payload is for CDR
    value = value_with(2000, 0, 1);
    published = pub.publish(value);
    ASSERT_FALSE(published);
    EXPECT_EQ(published.error(), icom::Errc::too_large);
  }
  ASSERT_TRUE(pub.publish(value_with(10, 2, 2)));
  auto sample = sub.receive(2s);
  ASSERT_TRUE(sample);
  EXPECT_EQ(**sample, value_with(10, 2, 2));
}

struct Total {
  std::uint64_t sum = 0;
};

TEST_P(Typed, RequestsAndRepliesOfEveryKind) {
  icom::Domain domain(unique_system("typed-rr"));
  // Variable request and reply.
  auto replier = domain.replier<t::Sample, t::Sample>(topic("echo", GetParam()));
  auto requester = domain.requester<t::Sample, t::Sample>(topic("echo", GetParam()));
  std::thread server([&] {
    for (int i = 0; i < 3; ++i) {
      auto served = replier.serve(
          [](const t::Sample& request) {
            t::Sample reply = request;
            reply.name += "!";
            return reply;
          },
          5s);
      ASSERT_TRUE(served);
    }
  });
  for (std::uint8_t i = 0; i < 3; ++i) {
    const t::Sample request = value_with(i * 100u, i, i);
    auto reply = requester.request(request, 5s);
    ASSERT_TRUE(reply) << reply.error().message();
    t::Sample expected = request;
    expected.name += "!";
    EXPECT_EQ(**reply, expected);
  }
  server.join();

  // A variable request, a trivially copyable reply.
  auto summer = domain.replier<t::Sample, Total>(topic("sum", GetParam()));
  auto asker = domain.requester<t::Sample, Total>(topic("sum", GetParam()));
  std::thread sum_server([&] {
    auto served = summer.serve(
        [](const t::Sample& request) {
          Total total;
          for (auto v : request.v) total.sum += static_cast<std::uint64_t>(v);
          return total;
        },
        5s);
    ASSERT_TRUE(served);
  });
  t::Sample request;
  request.v = {1, 2, 3, 4};
  auto total = asker.request(request, 5s);
  ASSERT_TRUE(total);
  EXPECT_EQ(total->get()->sum, 10u);
  sum_server.join();
}

INSTANTIATE_TEST_SUITE_P(Transports, Typed, ::testing::Values(icom::Transport::inproc, icom::Transport::shm),
                         [](const auto& param_info) {
                           return std::string(icom::to_string(param_info.param));
                         });

TEST(TypedInproc, TheObjectItselfIsHandedOver) {
  icom::Domain domain(unique_system("typed-zero"));
  auto sub = domain.subscriber<t::Sample>(topic("zero", icom::Transport::inproc));
  auto pub = domain.publisher<t::Sample>(topic("zero", icom::Transport::inproc));
  t::Sample value = value_with(1000, 100000, 1);
  const char* text = value.name.data();
  const std::int32_t* numbers = value.v.data();
  ASSERT_TRUE(pub.publish(std::move(value)));
  auto sample = sub.receive(2s);
  ASSERT_TRUE(sample);
  EXPECT_EQ((*sample)->name.data(), text);  // the writer's buffers, not copies
  EXPECT_EQ((*sample)->v.data(), numbers);
  EXPECT_TRUE(sample->serialized().empty());
}

TEST(TypedShm, TheSlotHoldsTheCdrBody) {
  icom::Domain domain(unique_system("typed-cdr"));
  auto sub = domain.subscriber<t::Sample>(topic("cdr", icom::Transport::shm));
  auto pub = domain.publisher<t::Sample>(topic("cdr", icom::Transport::shm));
  ASSERT_TRUE(pub.publish(cyclone_value()));
  auto sample = sub.receive(2s);
  ASSERT_TRUE(sample);
  ASSERT_EQ(sample->serialized().size(), 89u);
  EXPECT_EQ(0, std::memcmp(sample->serialized().data(), body_of(kCycloneSample).data(), 89));
}

TEST(TypedShm, TopicsOfOneNameAndAnotherDefinitionDoNotMeet) {
  icom::Domain domain(unique_system("typed-id"));
  auto sub = domain.subscriber<t::Sample>(topic("id", icom::Transport::shm));
  auto options = topic("id", icom::Transport::shm);
  options.max_payload = sizeof(t::Inner);
  EXPECT_THROW(domain.publisher<t::Inner>(options), icom::Error);
  EXPECT_THROW(domain.publisher<icom_test::Pose>(topic("id", icom::Transport::shm)), icom::Error);
}

// A slot scribbled between publish and receive (another process's memory: it may be
// anything): the reader refuses it, counts it, and takes the next message.
TEST(TypedShm, MalformedCdrInASlotIsRefusedCountedAndSkipped) {
  icom::Domain domain(unique_system("typed-bad"));
  auto options = topic("bad", icom::Transport::shm);
  options.max_payload = 64u << 10;
  options.policy = icom::Policy::block;  // every message, in order
  auto sub = domain.subscriber<t::Sample>(options);
  auto pub = domain.publisher<t::Sample>(options);
  t::Sample marked;
  marked.name = "MARKER-MARKER-MARKER";
  ASSERT_TRUE(pub.publish(marked));
  {
    const std::string path = domain.segment_name("bad");
    const int fd = ::open(path.c_str(), O_RDWR);
    ASSERT_GE(fd, 0) << path;
    struct stat st {};
    ASSERT_EQ(::fstat(fd, &st), 0);
    auto* base = static_cast<std::uint8_t*>(
        ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
    ::close(fd);
    ASSERT_NE(base, MAP_FAILED);
    void* found =
        ::memmem(base, static_cast<std::size_t>(st.st_size), marked.name.data(), marked.name.size());
    ASSERT_NE(found, nullptr);
    auto* length = static_cast<std::uint8_t*>(found) - 4;  // the string's length: now past the slot
    length[0] = 0xF0, length[1] = 0xFF, length[2] = 0xFF, length[3] = 0x7F;
    ::munmap(base, static_cast<std::size_t>(st.st_size));
  }
  ASSERT_TRUE(pub.publish(value_with(3, 3, 3)));
  auto sample = sub.receive(2s);
  ASSERT_TRUE(sample);
  EXPECT_EQ(**sample, value_with(3, 3, 3));
  EXPECT_EQ(sub.statistics().dropped, 1u);
}

}  // namespace
