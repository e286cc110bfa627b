// The writers' copying publish() over DDS: publish(const T&) and publish(header, payload) write
// the envelope straight from the caller's bytes (DdsTransport::publish_copy), without a slot.
// What arrives, the counters and sequences, and what is refused must be what a loaned
// publish gives (tests/dds/patterns_test.cpp covers the patterns that publish by copy too:
// PUSH-PULL routing, REQ-REP, ROS 2 images).

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <vector>

#include "dds_test_support.hpp"

struct Telemetry {
  std::uint64_t id;
  std::array<std::uint8_t, 200> bytes;
  double value;
};
ICOM_MESSAGE(Telemetry, "test::Telemetry");

namespace {

using namespace std::chrono_literals;
using dds_test::eventually;
using dds_test::make_domain;
using dds_test::pattern_bytes;
using dds_test::topic;
using dds_test::unique;


icom::TopicOptions frame_topic(const std::string& name) {
  auto options = topic(name);
  options.max_payload = 2u << 20;
  options.policy = icom::Policy::block;  // KEEP_ALL: every message, in order
  options.depth = 4;
  options.block_timeout = 5s;
  return options;
}

// Publishes empty frames until the subscriber has matched and received one; drains it.
void match(icom::Publisher<icom::Frame>& pub, icom::Subscriber<icom::Frame>& sub) {
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(icom::FrameHeader{}, {}));
    return sub.receive(20ms).ok();
  }));
  while (sub.receive(100ms)) {
  }
}

TEST(DdsPublishCopy, FramesArriveByteIdenticalAtEverySize) {
  const auto system = unique("copyframes");
  auto a = make_domain(system);
  auto b = make_domain(system);
  const auto options = frame_topic("copy/frames");
  auto sub = b.subscriber<icom::Frame>(options);
  auto pub = a.publisher<icom::Frame>(options);
  match(pub, sub);
  const auto before_pub = pub.statistics();
  const auto before_sub = sub.statistics();
  std::uint64_t last_sequence = 0;
  std::uint64_t bytes = 0;
  // 0, one datagram, 64 KiB + 1 (two 61440-byte fragments), 1.5 MB (25 fragments).
  const std::vector<std::size_t> sizes = {0, 64, 4096, 65537, 1500000};
  for (const std::size_t size : sizes) {
    const auto payload = pattern_bytes(size, static_cast<std::uint8_t>(size * 7 + 3));
    icom::FrameHeader header{};
    header.sequence = 1000 + size;
    header.timestamp_ns = -5;
    header.user_tag = 0xfeedfacecafe;
    header.width = size >= 4096 ? 64 : 0;
    header.height = size >= 4096 ? static_cast<std::uint32_t>(size / 64) : 0;
    header.stride = header.width;
    header.pixel_format = size >= 4096 ? icom::PixelFormat::gray8 : icom::PixelFormat::unknown;
    header.payload_size = 12345;  // the caller's is replaced by the payload's length
    const auto published = pub.publish(header, payload);
    ASSERT_TRUE(published) << published.error().message();
    bytes += sizeof(icom::FrameHeader) + size;
    auto sample = sub.receive(5s);
    ASSERT_TRUE(sample) << sample.error().message();
    EXPECT_EQ(sample->header().sequence, 1000 + size);
    EXPECT_EQ(sample->header().timestamp_ns, -5);
    EXPECT_EQ(sample->header().user_tag, 0xfeedfacecafeu);
    EXPECT_EQ(sample->header().width, header.width);
    EXPECT_EQ(sample->header().height, header.height);
    EXPECT_EQ(sample->header().stride, header.stride);
    EXPECT_EQ(sample->header().pixel_format, header.pixel_format);
    EXPECT_EQ(sample->header().payload_size, size);
    ASSERT_EQ(sample->payload().size(), size);
    if (size != 0) {
      EXPECT_EQ(std::memcmp(sample->payload().data(), payload.data(), size), 0) << size;
    }
    // Per-writer sequence, one step per publish; a publish time of this host's clock.
    if (last_sequence != 0) {
      EXPECT_EQ(sample->sequence(), last_sequence + 1);
    }
    last_sequence = sample->sequence();
    EXPECT_GT(sample->publish_time_ns(), 0);
    EXPECT_EQ(sample->skipped(), 0u);
  }
  const auto after_pub = pub.statistics();
  const auto after_sub = sub.statistics();
  EXPECT_EQ(after_pub.messages - before_pub.messages, sizes.size());
  EXPECT_EQ(after_pub.bytes - before_pub.bytes, bytes);
  EXPECT_EQ(after_sub.messages - before_sub.messages, sizes.size());
  EXPECT_EQ(after_sub.bytes - before_sub.bytes, bytes);
  EXPECT_EQ(after_pub.would_block, 0u);
}

TEST(DdsPublishCopy, CopiedAndLoanedPublishesCountAndNumberAlike) {
  const auto system = unique("copymixed");
  auto a = make_domain(system);
  auto b = make_domain(system);
  const auto options = frame_topic("copy/mixed");
  auto sub = b.subscriber<icom::Frame>(options);
  auto pub = a.publisher<icom::Frame>(options);
  match(pub, sub);
  const auto before = pub.statistics();
  const auto payload = pattern_bytes(70000, 5);
  for (std::uint64_t i = 0; i < 6; ++i) {
    icom::FrameHeader header{};
    header.sequence = i;
    if (i % 2 == 0) {
      ASSERT_TRUE(pub.publish(header, payload));
    } else {
      auto loan = pub.loan(payload.size());
      ASSERT_TRUE(loan);
      loan->header() = header;
      loan->header().payload_size = payload.size();
      std::memcpy(loan->payload().data(), payload.data(), payload.size());
      ASSERT_TRUE(pub.publish(std::move(*loan)));
    }
  }
  std::uint64_t previous = 0;
  for (std::uint64_t i = 0; i < 6; ++i) {
    auto sample = sub.receive(5s);
    ASSERT_TRUE(sample) << sample.error().message();
    EXPECT_EQ(sample->header().sequence, i);
    ASSERT_EQ(sample->payload().size(), payload.size());
    EXPECT_EQ(std::memcmp(sample->payload().data(), payload.data(), payload.size()), 0);
    if (previous != 0) {
      EXPECT_EQ(sample->sequence(), previous + 1);
    }
    previous = sample->sequence();
  }
  const auto after = pub.statistics();
  EXPECT_EQ(after.messages - before.messages, 6u);
  EXPECT_EQ(after.bytes - before.bytes, 6 * (sizeof(icom::FrameHeader) + payload.size()));
}

TEST(DdsPublishCopy, StructsArriveByteIdentical) {
  const auto system = unique("copystructs");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("copy/telemetry");
  options.policy = icom::Policy::block;
  options.depth = 8;
  auto sub = b.subscriber<Telemetry>(options);
  auto pub = a.publisher<Telemetry>(options);
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(Telemetry{0, {}, 0}));
    return sub.receive(20ms).ok();
  }));
  while (sub.receive(100ms)) {
  }
  const auto before = pub.statistics();
  std::vector<Telemetry> sent;
  for (std::uint64_t i = 1; i <= 5; ++i) {
    Telemetry value{};
    value.id = i;
    for (std::size_t k = 0; k < value.bytes.size(); ++k)
      value.bytes[k] = static_cast<std::uint8_t>(k * i + 1);
    value.value = 0.5 * static_cast<double>(i);
    sent.push_back(value);
    ASSERT_TRUE(pub.publish(value));
  }
  for (const auto& value : sent) {
    auto sample = sub.receive(5s);
    ASSERT_TRUE(sample) << sample.error().message();
    EXPECT_EQ(std::memcmp(sample->get(), &value, sizeof value), 0) << value.id;
  }
  const auto after = pub.statistics();
  EXPECT_EQ(after.messages - before.messages, 5u);
  EXPECT_EQ(after.bytes - before.bytes, 5 * sizeof(Telemetry));
}

TEST(DdsPublishCopy, RefusedAsALoanedPublishWouldBe) {
  const auto system = unique("copyrefused");
  auto a = make_domain(system);
  auto options = frame_topic("copy/refused");
  options.max_payload = 100000;
  auto pub = a.publisher<icom::Frame>(options);
  const auto big = pattern_bytes(100001, 1);
  // Above max_payload: the error a loan of that size gets.
  const auto loaned = pub.loan(big.size());
  ASSERT_FALSE(loaned);
  const auto copied = pub.publish(icom::FrameHeader{}, big);
  ASSERT_FALSE(copied);
  EXPECT_EQ(copied.error(), icom::Errc::too_large);
  EXPECT_EQ(copied.error().code(), loaned.error().code());
  EXPECT_EQ(copied.error().topic(), "copy/refused");
  // Dimensions the payload cannot hold: what every receiver would refuse, refused here.
  const auto small = pattern_bytes(100, 2);
  icom::FrameHeader absurd{};
  absurd.width = 100;
  absurd.height = 100;
  absurd.pixel_format = icom::PixelFormat::gray8;
  const auto refused = pub.publish(absurd, small);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error(), icom::Errc::type_mismatch);
  auto loan = pub.loan(small.size());
  ASSERT_TRUE(loan);
  loan->header() = absurd;
  loan->header().payload_size = small.size();
  const auto refused_loan = pub.publish(std::move(*loan));
  ASSERT_FALSE(refused_loan);
  EXPECT_EQ(refused_loan.error().code(), refused.error().code());
  EXPECT_EQ(pub.statistics().messages, 0u);
  // Closed: stopped, as a loan would be.
  pub.close();
  const auto stopped = pub.publish(icom::FrameHeader{}, small);
  ASSERT_FALSE(stopped);
  EXPECT_EQ(stopped.error(), icom::Errc::stopped);
}

TEST(DdsPublishCopy, NeedsNoSlotWhileEveryLoanIsHeld) {
  const auto system = unique("copyheld");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = frame_topic("copy/held");
  options.max_held = 1;
  auto sub = b.subscriber<icom::Frame>(options);
  auto pub = a.publisher<icom::Frame>(options);
  match(pub, sub);
  std::vector<icom::Loan<icom::Frame>> held;
  for (;;) {
    auto loan = pub.loan(16);
    if (!loan) {
      EXPECT_EQ(loan.error(), icom::Errc::would_block);
      break;
    }
    held.push_back(std::move(*loan));
    ASSERT_LE(held.size(), 64u);
  }
  EXPECT_EQ(held.size(), options.depth + options.max_held);
  // The bytes are serialised from the caller's memory: no slot is needed.
  const auto payload = pattern_bytes(16, 3);
  icom::FrameHeader header{};
  header.sequence = 77;
  ASSERT_TRUE(pub.publish(header, payload));
  auto sample = sub.receive(5s);
  ASSERT_TRUE(sample) << sample.error().message();
  EXPECT_EQ(sample->header().sequence, 77u);
  EXPECT_EQ(std::memcmp(sample->payload().data(), payload.data(), payload.size()), 0);
}

}  // namespace
