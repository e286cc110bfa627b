// icom's own serdata for the envelope (icom/src/dds/envelope_serdata.hpp): large loaned frames go out
// from the slot's memory, large received ones become the reader's slot, everything else is
// serialised into recycled blocks. What must hold: every byte and field arrives at every
// size and path (loan and copy, one reader or several, icom or a plain Cyclone peer with the
// idlc type at the other end), payloads stay 64-byte aligned, and the recycler reuses and
// bounds its blocks. (Across processes, over the network: tests/dds/multiprocess_test.cpp.)

#include <gtest/gtest.h>

#include <dds/dds.h>

#include <cstring>
#include <vector>

#include "dds/decode.hpp"
#include "dds/envelope_serdata.hpp"
#include "dds_test_support.hpp"
#include "foreign_peer.hpp"
#include "icom_dds.h"

namespace {

using namespace std::chrono_literals;
using dds_test::eventually;
using dds_test::make_domain;
using dds_test::pattern_bytes;
using dds_test::topic;
using dds_test::unique;
namespace d = icom::internal::dds;

// Sizes on both sides of the 16 KiB (zero-copy write) and 64 KiB (adoption, recycling)
// thresholds, fragmented and not, in an order that makes blocks of one size serve another.
const std::vector<std::size_t> kSizes = {100,      20000, 70000,   1500000, 65536,
                                         3u << 20, 16384, 1500000, 9u << 20};

icom::TopicOptions large_frames(const std::string& name) {
  auto options = topic(name);
  options.max_payload = 10u << 20;
  options.policy = icom::Policy::block;
  options.depth = 4;
  options.block_timeout = 5s;
  return options;
}

void fill(icom::FrameHeader& header, std::size_t size, std::uint64_t sequence) {
  const std::uint32_t width = size >= 1024 ? 1024 : static_cast<std::uint32_t>(size);
  header.width = width;
  header.height = static_cast<std::uint32_t>(size / width);
  header.stride = width;
  header.pixel_format = icom::PixelFormat::gray8;
  header.sequence = sequence;
  header.timestamp_ns = static_cast<std::int64_t>(sequence) * 1000 + 7;
  header.user_tag = ~sequence;
}

// Publishes by loan (even `sequence`) or by copy (odd), as `sequence`.
void publish(icom::Publisher<icom::Frame>& pub, std::size_t size, std::uint64_t sequence,
             const std::vector<std::byte>& payload) {
  if (sequence % 2 == 0) {
    auto loan = pub.loan(size);
    ASSERT_TRUE(loan) << loan.error().message();
    fill(loan->header(), size, sequence);
    std::memcpy(loan->payload().data(), payload.data(), size);
    auto published = pub.publish(std::move(*loan));
    ASSERT_TRUE(published) << published.error().message();
  } else {
    icom::FrameHeader header{};
    fill(header, size, sequence);
    auto published = pub.publish(header, payload);
    ASSERT_TRUE(published) << published.error().message();
  }
}

// The next frame other than the matching probes (sequence 0), checked against what was sent.
void expect_frame(icom::Subscriber<icom::Frame>& sub, std::size_t size, std::uint64_t sequence,
                  const std::vector<std::byte>& payload, std::vector<icom::FrameSample>* keep = nullptr) {
  icom::Result<icom::FrameSample> sample(icom::Errc::timeout);
  do {
    sample = sub.receive(10s);
    ASSERT_TRUE(sample) << "frame " << sequence << ": " << sample.error().message();
  } while (sample->header().sequence == 0);
  icom::FrameHeader want{};
  fill(want, size, sequence);
  EXPECT_EQ(sample->header().sequence, sequence);
  EXPECT_EQ(sample->header().timestamp_ns, want.timestamp_ns);
  EXPECT_EQ(sample->header().user_tag, want.user_tag);
  EXPECT_EQ(sample->header().width, want.width);
  EXPECT_EQ(sample->header().payload_size, size);
  ASSERT_EQ(sample->payload().size(), size) << "frame " << sequence;
  EXPECT_EQ(std::memcmp(sample->payload().data(), payload.data(), size), 0) << "frame " << sequence;
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(sample->payload().data()) % 64, 0u) << "frame " << sequence;
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(&sample->header()) % 64, 0u) << "frame " << sequence;
  if (keep != nullptr) keep->push_back(std::move(*sample));
}

void match(icom::Publisher<icom::Frame>& pub, std::vector<icom::Subscriber<icom::Frame>*> subs) {
  for (auto* sub : subs) {
    ASSERT_TRUE(eventually([&] {
      EXPECT_TRUE(pub.publish(icom::FrameHeader{}, {}));
      return sub->receive(20ms).ok();
    }));
  }
}

TEST(DdsSerdata, RecyclerReusesLargeBlocksAndBoundsWhatItKeeps) {
  d::Recycler* recycler = d::Recycler::create();
  const d::Block small = recycler->acquire(100);
  ASSERT_NE(small.data, nullptr);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(small.data) % 64, 0u);
  recycler->release(small);
  EXPECT_EQ(recycler->kept(), 0u) << "small blocks go back to the heap";

  const d::Block large = recycler->acquire(1u << 20);
  ASSERT_NE(large.data, nullptr);
  EXPECT_GE(large.capacity, 1u << 20);
  std::memset(large.data, 1, large.capacity);  // all of it is usable
  recycler->release(large);
  EXPECT_EQ(recycler->kept(), 1u);
  const d::Block again = recycler->acquire(900000);
  EXPECT_EQ(again.data, large.data) << "a kept block that fits is reused";
  EXPECT_EQ(recycler->kept(), 0u);
  const d::Block tiny = recycler->acquire(d::Recycler::kMinKept);
  recycler->release(again);
  const d::Block other = recycler->acquire(d::Recycler::kMinKept);
  EXPECT_NE(other.data, again.data) << "a 1 MiB block is not spent on 64 KiB";
  recycler->release(tiny);
  recycler->release(other);

  std::vector<d::Block> many;
  for (std::size_t i = 0; i < d::Recycler::kMaxKeptBlocks + 8; ++i)
    many.push_back(recycler->acquire(1u << 17));
  for (const auto& block : many) recycler->release(block);
  EXPECT_LE(recycler->kept(), d::Recycler::kMaxKeptBlocks);
  recycler->retain();  // a second owner (as a serdata holding a block would be)
  recycler->drop();
  EXPECT_LE(recycler->kept(), d::Recycler::kMaxKeptBlocks) << "still alive after one of two owners let go";
  recycler->drop();  // the last: frees what it kept (ASan would see a leak otherwise)
}

// Two Domains of one process: Cyclone delivers the writer's own serdata to the reader (the
// writer's history still holds it), so the reader copies it out, loan or not.
// A loan goes out from its slot when it fills a quarter of it: two topics' `max_payload`s put
// each size on both sides of that rule too.
TEST(DdsSerdata, LoanedAndCopiedFramesArriveIntactAtEverySize) {
  const auto system = unique("serdata");
  auto a = make_domain(system);
  auto b = make_domain(system);
  for (const std::size_t max_payload : {std::size_t{10u << 20}, std::size_t{1600000}}) {
    auto options = large_frames("serdata/sizes" + std::to_string(max_payload));
    options.max_payload = max_payload;
    auto sub = b.subscriber<icom::Frame>(options);
    auto pub = a.publisher<icom::Frame>(options);
    match(pub, {&sub});
    std::uint64_t sequence = 0;
    for (int round = 0; round < 2; ++round) {
      for (const std::size_t size : kSizes) {
        if (size > max_payload) continue;
        ++sequence;
        const auto payload = pattern_bytes(size, static_cast<std::uint8_t>(sequence));
        publish(pub, size, sequence, payload);
        expect_frame(sub, size, sequence, payload);
        publish(pub, size, ++sequence, payload);  // the other way (loan / copy) too
        expect_frame(sub, size, sequence, payload);
      }
    }
    EXPECT_EQ(sub.statistics().dropped, 0u);
  }
}

// Two icom readers of one topic in one process share each received sample: neither may take
// its memory, both get every byte, also while the other still holds its samples.
TEST(DdsSerdata, TwoReadersOfOneTopicInAProcessBothGetEveryByte) {
  const auto system = unique("serdata2");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = large_frames("serdata/shared");
  options.max_held = 4;
  auto first = b.subscriber<icom::Frame>(options);
  auto second = b.subscriber<icom::Frame>(options);
  auto pub = a.publisher<icom::Frame>(options);
  match(pub, {&first, &second});
  while (first.receive(100ms)) {
  }
  while (second.receive(100ms)) {
  }
  std::vector<icom::FrameSample> held;
  std::uint64_t sequence = 100;
  for (const std::size_t size : {std::size_t{70000}, std::size_t{1500000}, std::size_t{3u << 20}}) {
    ++sequence;
    const auto payload = pattern_bytes(size, static_cast<std::uint8_t>(sequence));
    publish(pub, size, sequence, payload);
    expect_frame(first, size, sequence, payload, &held);
    expect_frame(second, size, sequence, payload, &held);
  }
  // What the first reader holds did not change when the second took its copy.
  for (std::size_t i = 0; i < held.size(); ++i) {
    const auto size = held[i].payload().size();
    const auto payload = pattern_bytes(size, static_cast<std::uint8_t>(held[i].header().sequence));
    EXPECT_EQ(std::memcmp(held[i].payload().data(), payload.data(), size), 0) << i;
  }
}

// A plain Cyclone reader (the idlc type, Cyclone's own deserialiser) reads what icom writes
// from a loaned slot: the bytes of icom's serdata are the idlc type's serialised form.
TEST(DdsSerdata, PlainCycloneReaderReadsLoanedFrames) {
  const auto system = unique("serdata-plain-reader");
  auto a = make_domain(system);
  const auto options = large_frames("serdata/plain");
  auto pub = a.publisher<icom::Frame>(options);
  const auto [participant, reader] = dds_test::foreign_envelope_endpoint(system, "icom/serdata/plain", false);
  ASSERT_GT(participant, 0);
  ASSERT_GT(reader, 0) << "no plain reader, or it did not match";
  const std::vector<std::size_t> sizes = {20000, 1500000, 9u << 20};
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    const auto payload = pattern_bytes(sizes[i], static_cast<std::uint8_t>(i + 1));
    publish(pub, sizes[i], 2 * (i + 1), payload);  // even: by loan, from the slot's memory
  }
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info{};
    ASSERT_TRUE(eventually([&] { return dds_take(reader, samples, &info, 1, 1) == 1; })) << i;
    const auto* sample = static_cast<const icom_dds_Envelope2*>(samples[0]);
    d::Expectation expect{d::type_id("icom::Frame", 0, 0, true, static_cast<int>(icom::Pattern::pub_sub)),
                          true, 0, options.max_payload};
    // Its fields, as the decoder reads them from the bytes the plain reader re-serialises.
    std::vector<std::byte> cdr(4 + 100 + 4 + sample->data._length + 3);
    cdr[1] = std::byte{1};  // XCDR1 little-endian
    std::memcpy(cdr.data() + 4, sample->fields, 100);
    std::memcpy(cdr.data() + 104, &sample->data._length, 4);
    std::memcpy(cdr.data() + 108, sample->data._buffer, sample->data._length);
    cdr.resize(108 + sample->data._length);
    d::Envelope envelope;
    ASSERT_EQ(d::decode_envelope(cdr, expect, envelope), d::DecodeError::ok) << i;
    EXPECT_EQ(envelope.header.sequence, 2 * (i + 1));
    ASSERT_EQ(sample->data._length, sizes[i]);
    const auto payload = pattern_bytes(sizes[i], static_cast<std::uint8_t>(i + 1));
    EXPECT_EQ(std::memcmp(sample->data._buffer, payload.data(), sizes[i]), 0) << i;
    dds_return_loan(reader, samples, 1);
  }
  dds_delete(participant);
}

// A plain Cyclone writer's large envelopes reach icom: converted into icom's serdata (a
// "received" one). With one icom reader of the topic in the process the reader adopts its
// block; with two, both share that one serdata and each must copy (were the first to take the
// block, the second would find the sample empty).
void plain_writer_to_icom(int readers) {
  const auto system = unique("serdata-plain-writer");
  auto a = make_domain(system);
  const auto options = large_frames("serdata/plainw");
  std::vector<icom::Subscriber<icom::Frame>> subs;
  for (int i = 0; i < readers; ++i) subs.push_back(a.subscriber<icom::Frame>(options));
  const auto [participant, writer] = dds_test::foreign_envelope_endpoint(system, "icom/serdata/plainw", true,
                                                                         static_cast<std::uint32_t>(readers));
  ASSERT_GT(participant, 0);
  ASSERT_GT(writer, 0) << "no plain writer, or it did not match";
  const std::uint64_t frame_type =
      d::type_id("icom::Frame", 0, 0, true, static_cast<int>(icom::Pattern::pub_sub));
  // One frame `sequence` of `payload`, as the idlc type's plain writer sends it.
  const auto write = [&](std::uint64_t sequence, const std::vector<std::byte>& payload) {
    d::Envelope fields;
    fields.type_id = frame_type;
    fields.seq = sequence;
    fields.flags = d::kFlagFrame;
    fill(fields.header, payload.size(), sequence);
    fields.header.payload_size = payload.size();
    icom_dds_Envelope2 sample{};
    d::encode_fixed(fields, sample.fields);
    sample.data._buffer = reinterpret_cast<std::uint8_t*>(const_cast<std::byte*>(payload.data()));
    sample.data._length = static_cast<std::uint32_t>(payload.size());
    sample.data._maximum = sample.data._length;
    return dds_write(writer, &sample);
  };
  std::vector<icom::FrameSample> held;  // held, so that the next sample's block is another
  const std::vector<std::size_t> sizes = {70000, 1500000, 4u << 20};
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    const auto payload = pattern_bytes(sizes[i], static_cast<std::uint8_t>(40 + i));
    ASSERT_EQ(write(40 + i, payload), 0);
    for (auto& sub : subs) expect_frame(sub, sizes[i], 40 + i, payload, &held);
  }
  // More frames than a reader has slots, each released before the next: an adopted slot goes
  // back like any other.
  held.clear();
  for (std::uint64_t n = 0; n < 3 * (options.depth + options.max_held); ++n) {
    const auto payload = pattern_bytes(70000, static_cast<std::uint8_t>(n));
    ASSERT_EQ(write(100 + n, payload), 0);
    for (auto& sub : subs) expect_frame(sub, 70000, 100 + n, payload);
  }
  for (auto& sub : subs) {
    EXPECT_EQ(sub.statistics().dropped, 0u);
    EXPECT_EQ(sub.statistics().would_block, 0u);
  }
  dds_delete(participant);
}

TEST(DdsSerdata, PlainCycloneWritersLargeFramesReachIcom) {
  plain_writer_to_icom(1);
}

TEST(DdsSerdata, PlainCycloneWritersLargeFramesReachTwoIcomReadersOfAProcess) {
  plain_writer_to_icom(2);
}

}  // namespace
