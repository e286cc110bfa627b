// The lock-free fast paths of the slot protocol (icom/src/channel.hpp): keep_latest writers
// publishing without the mutex, concurrently with each other and with readers; subscribers
// going straight to the lane's head (and falling back to the scan when the head is stale or
// scribbled); the TSC-interpolated publish clock (icom/src/publish_clock.hpp).

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <set>
#include <thread>
#include <vector>

#include "channel/layout.hpp"  // white-box: the lane head
#include "publish_clock.hpp"  // white-box: the clock
#include "test_support.hpp"

namespace {

using namespace std::chrono_literals;
using icom::Errc;
using icom_test::Pose;
namespace layout = icom::internal;

class FastPath : public ::testing::TestWithParam<icom::Transport> {
 protected:
  icom::TopicOptions topic(const std::string& name) const {
    return icom::TopicOptions{.name = name, .transport = GetParam()};
  }
  icom::Domain domain{icom_test::unique_system("fastpath")};
};

// Several keep_latest publishers at once (lock-free publishes racing): every subscriber sees
// strictly increasing sequences, counts its skips exactly, and ends on the newest message.
TEST_P(FastPath, ConcurrentKeepLatestPublishersKeepOrderAndEndOnTheNewest) {
  auto options = topic("race");
  options.wait = icom::WaitStrategy::busy_poll;
  constexpr int writers = 3;
  constexpr int per_writer = 3000;
  constexpr std::uint64_t total = writers * per_writer;
  std::vector<icom::Publisher<Pose>> pubs;
  for (int w = 0; w < writers; ++w) pubs.push_back(domain.publisher<Pose>(options));
  auto sub = domain.subscriber<Pose>(options);
  std::atomic<int> running{writers};
  std::vector<std::thread> threads;
  for (int w = 0; w < writers; ++w) {
    threads.emplace_back([&, w] {
      for (int i = 0; i < per_writer; ++i) {
        auto result = pubs[static_cast<std::size_t>(w)].publish(Pose{0, 0, 0, std::uint64_t(i)});
        if (!result) {
          EXPECT_EQ(result.error(), Errc::would_block);
        }
      }
      running.fetch_sub(1);
    });
  }
  std::uint64_t last = 0, received = 0, skipped = 0;
  auto take = [&](auto& sample) {
    ASSERT_GT(sample->sequence(), last);
    ASSERT_LE(sample->sequence(), total);
    skipped += sample->skipped();
    last = sample->sequence();
    ++received;
  };
  while (running.load() != 0) {
    auto sample = sub.receive(1ms);
    if (sample) take(sample);
  }
  for (auto& thread : threads) thread.join();
  while (true) {
    auto sample = sub.try_receive();
    if (!sample) break;
    take(sample);
  }
  const std::uint64_t would_block = pubs[0].statistics().would_block + pubs[1].statistics().would_block +
                                    pubs[2].statistics().would_block;
  // Every publish drew a sequence (a refused loan draws none): the newest is the last one.
  EXPECT_EQ(last, total - would_block);
  EXPECT_GT(received, 0u);
  EXPECT_EQ(sub.statistics().skipped, skipped);
}

// keep_latest PUSH-PULL with racing pushers and pullers: each item reaches at most one puller,
// and every item is pulled, dropped by a pusher or still queued at the end.
TEST_P(FastPath, ConcurrentKeepLatestPushersDeliverEachItemAtMostOnce) {
  auto options = topic("work");
  options.wait = icom::WaitStrategy::spin_then_block;
  options.depth = 3;
  constexpr int pushers = 2;
  constexpr int pullers = 2;
  constexpr int per_pusher = 3000;
  std::vector<icom::Pusher<Pose>> pushing;
  std::vector<icom::Puller<Pose>> pulling;
  for (int i = 0; i < pushers; ++i) pushing.push_back(domain.pusher<Pose>(options));
  for (int i = 0; i < pullers; ++i) pulling.push_back(domain.puller<Pose>(options));
  std::atomic<bool> done{false};
  std::vector<std::vector<std::uint64_t>> got(pullers);
  std::vector<std::thread> threads;
  for (int i = 0; i < pullers; ++i) {
    threads.emplace_back([&, i] {
      auto& puller = pulling[static_cast<std::size_t>(i)];
      while (!done.load()) {
        if (auto item = puller.receive(1ms)) got[static_cast<std::size_t>(i)].push_back((*item)->id);
      }
      while (auto item = puller.try_receive()) got[static_cast<std::size_t>(i)].push_back((*item)->id);
    });
  }
  std::vector<std::thread> writers;
  std::atomic<std::uint64_t> pushed{0};
  for (int p = 0; p < pushers; ++p) {
    writers.emplace_back([&, p] {
      for (int i = 0; i < per_pusher; ++i) {
        const std::uint64_t id = static_cast<std::uint64_t>(p) * 1'000'000 + static_cast<std::uint64_t>(i);
        if (pushing[static_cast<std::size_t>(p)].publish(Pose{0, 0, 0, id})) pushed.fetch_add(1);
      }
    });
  }
  for (auto& writer : writers) writer.join();
  done.store(true);
  for (auto& thread : threads) thread.join();
  std::set<std::uint64_t> all;
  std::size_t count = 0;
  for (const auto& ids : got) {
    count += ids.size();
    all.insert(ids.begin(), ids.end());
  }
  EXPECT_EQ(all.size(), count) << "an item reached two pullers";
  std::uint64_t dropped = 0;
  for (auto& pusher : pushing) dropped += pusher.statistics().dropped;
  EXPECT_EQ(count + dropped, pushed.load());
}

// publish_time_ns is CLOCK_MONOTONIC at publish (interpolated: within microseconds).
TEST_P(FastPath, PublishTimeIsMonotonicClockAtPublish) {
  auto pub = domain.publisher<Pose>(topic("time"));
  auto sub = domain.subscriber<Pose>(topic("time"));
  std::this_thread::sleep_for(2ms);  // past the clock's first calibration span
  for (int i = 0; i < 200; ++i) {
    const std::int64_t before = layout::PublishClock::monotonic_ns();
    ASSERT_TRUE(pub.publish(Pose{}).ok());
    const std::int64_t after = layout::PublishClock::monotonic_ns();
    auto sample = sub.receive(1s);
    ASSERT_TRUE(sample);
    EXPECT_GE(sample->publish_time_ns(), before - layout::PublishClock::max_error_ns);
    EXPECT_LE(sample->publish_time_ns(), after + layout::PublishClock::max_error_ns);
    if (i % 50 == 0) std::this_thread::sleep_for(1500us);  // re-anchors
  }
}

// TopicOptions::timestamps = false: the writer does not stamp (publish_time_ns() is 0), the
// reader records no latency; every other combination of writer and reader still flows, and a
// timing reader never records a latency for an unstamped message. Both publish paths
// (keep_latest: lock-free; block: under the lock) and the busy-poll reader's sampling.
TEST_P(FastPath, TimestampsOffNeitherStampsNorTimes) {
  int round = 0;
  for (const auto policy : {icom::Policy::keep_latest, icom::Policy::block}) {
    for (const bool writer_stamps : {true, false}) {
      for (const bool reader_times : {true, false}) {
        const std::string name = "stamps-" + std::to_string(round++);
        auto writer_options = topic(name);
        writer_options.policy = policy;
        writer_options.timestamps = writer_stamps;
        auto reader_options = writer_options;
        reader_options.timestamps = reader_times;
        reader_options.wait = icom::WaitStrategy::busy_poll;
        auto sub = domain.subscriber<Pose>(reader_options);
        auto pub = domain.publisher<Pose>(writer_options);
        constexpr int count = 64;
        for (int i = 0; i < count; ++i) {
          ASSERT_TRUE(pub.publish(Pose{0, 0, 0, std::uint64_t(i)}).ok());
          auto sample = sub.receive(1s);
          ASSERT_TRUE(sample) << name;
          EXPECT_EQ((*sample)->id, std::uint64_t(i));
          if (writer_stamps) {
            EXPECT_GT(sample->publish_time_ns(), 0) << name;
          } else {
            EXPECT_EQ(sample->publish_time_ns(), 0) << name;
          }
        }
        const auto stats = sub.statistics();
        EXPECT_EQ(stats.messages, std::uint64_t(count)) << name;
        if (writer_stamps && reader_times) {
          EXPECT_EQ(stats.latency_count, std::uint64_t(count / 8))
              << name << ": busy-poll times one take in 8";
          EXPECT_LT(stats.latency_max_ns, std::uint64_t(10'000'000'000)) << name;
        } else {
          EXPECT_EQ(stats.latency_count, 0u) << name;
        }
      }
    }
  }
  icom::TopicOptions parsed;
  icom::set_option(parsed, "timestamps", "off");
  EXPECT_FALSE(parsed.timestamps);
  icom::set_option(parsed, "timestamps", "true");
  EXPECT_TRUE(parsed.timestamps);
  EXPECT_THROW(icom::set_option(parsed, "timestamps", "sometimes"), icom::Error);
}

INSTANTIATE_TEST_SUITE_P(Transports, FastPath,
                         ::testing::Values(icom::Transport::inproc, icom::Transport::shm),
                         [](const auto& param_info) {
                           return std::string(icom::to_string(param_info.param));
                         });

TEST(PublishClock, TracksTheMonotonicClock) {
  for (const bool tsc : {false, layout::PublishClock::tsc_is_clocksource()}) {
    layout::PublishClock clock(tsc);
    const auto end = std::chrono::steady_clock::now() + 30ms;
    std::int64_t previous_after = 0;
    while (std::chrono::steady_clock::now() < end) {
      const std::int64_t before = layout::PublishClock::monotonic_ns();
      const std::int64_t now = clock.now();
      const std::int64_t after = layout::PublishClock::monotonic_ns();
      ASSERT_GE(now, before - layout::PublishClock::max_error_ns);
      ASSERT_LE(now, after + layout::PublishClock::max_error_ns);
      ASSERT_GE(after, previous_after);
      previous_after = after;
    }
    EXPECT_EQ(clock.calibrated(), tsc);
  }
}

// A scribbled or stale head only costs the scan: the message is still delivered, and a
// head out of bounds is never followed.
TEST(FastPathHead, ScribbledHeadFallsBackToTheScan) {
  icom::Domain domain{icom_test::unique_system("head")};
  const icom::TopicOptions options{.name = "head", .transport = icom::Transport::shm};
  auto pub = domain.publisher<Pose>(options);
  auto sub = domain.subscriber<Pose>(options);
  const std::string name = domain.segment_name("head");
  const int fd = ::open(name.c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  struct stat info {};
  ::fstat(fd, &info);
  auto* base = static_cast<std::byte*>(
      ::mmap(nullptr, static_cast<std::size_t>(info.st_size), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
  ::close(fd);
  ASSERT_NE(base, MAP_FAILED);
  const auto& header = *reinterpret_cast<layout::SegmentHeader*>(base);
  layout::Geometry g;
  g.pattern = header.pattern;
  g.policy = header.policy;
  g.depth = header.depth;
  g.slot_count = header.slot_count;
  g.participant_capacity = header.participant_capacity;
  g.lane_count = header.lane_count;
  g.message_size[0] = header.message_size[0];
  ASSERT_TRUE(g.derive());
  auto& lane = *reinterpret_cast<layout::LaneHeader*>(base + g.lane_offset[0]);

  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());
  lane.head_index.store(1'000'000);  // out of bounds: never followed
  EXPECT_EQ(sub.try_receive().value()->id, 1u);
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 2}).ok());
  lane.head_index.store((lane.head_index.load() + 1) % g.slot_count);  // another slot: fails its check
  EXPECT_EQ(sub.try_receive().value()->id, 2u);
  EXPECT_EQ(sub.try_receive().error(), Errc::timeout);  // nothing new
  ::munmap(base, static_cast<std::size_t>(info.st_size));
}

}  // namespace
