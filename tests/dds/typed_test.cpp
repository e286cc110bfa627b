// Generated (IDL) types with strings and sequences over DDS, every pattern, between two
// Cyclone participants (two icom Domains): the CDR body of the type travels in icom's
// envelope, checked on receipt; the writer and reader agree on the type by name and hash.

#include <gtest/gtest.h>

#include <thread>

#include "../idl/handwritten_sample.hpp"
#include "dds_test_support.hpp"

namespace {

using namespace std::chrono_literals;
using dds_test::eventually;
using dds_test::make_domain;
using dds_test::topic;
using dds_test::unique;

t::Sample value_with(std::size_t text, std::size_t count, std::uint8_t seed) {
  t::Sample s;
  s.o = seed;
  s.d = seed * 0.25;
  s.name.assign(text, static_cast<char>('a' + seed % 26));
  for (std::size_t i = 0; i < count; ++i) s.v.push_back(static_cast<std::int32_t>(i * 3 + seed));
  s.b = true;
  s.in = {static_cast<std::int16_t>(-seed), 4.5};
  s.arr = {0.5f, 1.5f, 2.5f};
  s.c = t::Color::BLUE;
  s.bs = "12345678";  // bounded-full
  s.inners = {{7, 7.0}, {8, 8.0}};
  s.last = seed;
  return s;
}

icom::TopicOptions typed_topic(const std::string& name) {
  auto options = topic(name);
  options.policy = icom::Policy::block;
  options.depth = 8;
  options.max_payload = 4u << 20;
  return options;
}

TEST(DdsTyped, PubSubCarriesEmptyLongAndBoundedFullValues) {
  const std::string system = unique("typed");
  auto a = make_domain(system);
  auto b = make_domain(system);
  const std::string name = unique("samples");
  auto sub = b.subscriber<t::Sample>(typed_topic(name));
  auto pub = a.publisher<t::Sample>(typed_topic(name));
  ASSERT_TRUE(pub.wait_for_readers(1, 10s));
  const std::vector<t::Sample> values = {t::Sample{}, value_with(1u << 20, 200000, 3), value_with(5, 0, 4)};
  for (const auto& value : values) ASSERT_TRUE(pub.publish(value));
  for (const auto& value : values) {
    auto sample = sub.receive(10s);
    ASSERT_TRUE(sample) << sample.error().message();
    EXPECT_EQ(**sample, value);
    std::vector<std::byte> expected(icom::idl::cdr_size(value));
    std::size_t written = 0;
    ASSERT_TRUE(icom::idl::cdr_write(value, expected, written));
    ASSERT_EQ(sample->serialized().size(), written);  // the CDR body, as on shm
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), sample->serialized().begin()));
  }
  EXPECT_EQ(sub.statistics().dropped, 0u);
}

TEST(DdsTyped, PushPullAndHandlers) {
  const std::string system = unique("typed-pp");
  auto a = make_domain(system);
  auto b = make_domain(system);
  const std::string name = unique("work");
  auto pull = b.puller<t::Sample>(typed_topic(name));
  std::atomic<int> handled{0};
  std::mutex mutex;
  std::vector<std::string> names;
  pull.on_message([&](const icom::Sample<t::Sample>& sample) {
    std::lock_guard lock(mutex);
    names.push_back(sample->name);
    handled.fetch_add(1);
  });
  auto push = a.pusher<t::Sample>(typed_topic(name));
  ASSERT_TRUE(push.wait_for_readers(1, 10s));
  for (std::uint8_t i = 0; i < 10; ++i) {
    auto loan = push.loan();
    ASSERT_TRUE(loan);
    **loan = value_with(i, i, i);
    ASSERT_TRUE(push.publish(std::move(*loan)));
  }
  ASSERT_TRUE(eventually([&] { return handled.load() == 10; }));
  std::lock_guard lock(mutex);
  for (std::uint8_t i = 0; i < 10; ++i) EXPECT_EQ(names[i], value_with(i, i, i).name);
}

struct Count {
  std::uint64_t elements = 0;
};

TEST(DdsTyped, RequestsAndReplies) {
  const std::string system = unique("typed-rr");
  auto a = make_domain(system);
  auto b = make_domain(system);
  const std::string name = unique("echo");
  auto replier = b.replier<t::Sample, t::Sample>(typed_topic(name));
  auto requester = a.requester<t::Sample, t::Sample>(typed_topic(name));
  std::thread server([&] {
    for (int i = 0; i < 3; ++i) {
      auto served = replier.serve(
          [](const t::Sample& request) {
            t::Sample reply = request;
            std::reverse(reply.v.begin(), reply.v.end());
            return reply;
          },
          20s);
      ASSERT_TRUE(served) << served.error().message();
    }
  });
  for (std::uint8_t i = 0; i < 3; ++i) {
    const t::Sample request = value_with(100u * i, 10u * i, i);
    auto reply = requester.request(request, 20s);
    ASSERT_TRUE(reply) << reply.error().message();
    t::Sample expected = request;
    std::reverse(expected.v.begin(), expected.v.end());
    EXPECT_EQ(**reply, expected);
  }
  server.join();
}

TEST(DdsTyped, TooLargeForMaxPayloadIsRefusedAtTheWriter) {
  auto a = make_domain(unique("typed-big"));
  auto options = typed_topic(unique("big"));
  options.max_payload = 256;
  auto pub = a.publisher<t::Sample>(options);
  auto published = pub.publish(value_with(1000, 0, 1));
  ASSERT_FALSE(published);
  EXPECT_EQ(published.error(), icom::Errc::too_large);
}

}  // namespace
