// Endpoint statistics: the latency histogram on its own, and the publish-to-receive latency
// every reader of the zero-copy transports records (measured against real sleeps).

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <thread>

#include "endpoint_counters.hpp"
#include "test_support.hpp"

namespace {

using namespace std::chrono_literals;
using icom::internal::LatencyHistogram;
using icom_test::Answer;
using icom_test::Pose;
using icom_test::Query;

double relative_error(std::uint64_t got, std::uint64_t want) {
  return std::abs(static_cast<double>(got) - static_cast<double>(want)) / static_cast<double>(want);
}

TEST(LatencyHistogram, BucketsAreExactBelow32AndWithin1Point6PercentAbove) {
  for (std::uint64_t v = 0; v < 32; ++v)
    EXPECT_EQ(LatencyHistogram::value_of(LatencyHistogram::bucket_of(v)), v);
  std::size_t previous = 0;
  for (std::uint64_t v = 32; v < (std::uint64_t{1} << 36); v += v / 97 + 1) {
    const std::size_t bucket = LatencyHistogram::bucket_of(v);
    ASSERT_LT(bucket, LatencyHistogram::bucket_count);
    ASSERT_GE(bucket, previous) << v;  // monotonic
    previous = bucket;
    ASSERT_LE(relative_error(LatencyHistogram::value_of(bucket), v), 1.0 / 64 + 1e-9) << v;
  }
  EXPECT_EQ(LatencyHistogram::bucket_of(std::uint64_t{1} << 40), LatencyHistogram::bucket_count - 1);
  EXPECT_EQ(LatencyHistogram::bucket_of(~std::uint64_t{0}), LatencyHistogram::bucket_count - 1);
}

TEST(LatencyHistogram, PercentilesCountAndMaximum) {
  LatencyHistogram histogram;
  icom::EndpointStatistics empty;
  histogram.snapshot(empty);
  EXPECT_EQ(empty.latency_count, 0u);
  EXPECT_EQ(empty.latency_p50_ns, 0u);
  EXPECT_EQ(empty.latency_max_ns, 0u);

  for (std::int64_t v = 1; v <= 10000; ++v) histogram.record(v * 1000);  // 1 us .. 10 ms
  histogram.record(-5);                                                  // clocks a hair apart: 0
  icom::EndpointStatistics stats;
  histogram.snapshot(stats);
  EXPECT_EQ(stats.latency_count, 10001u);
  EXPECT_LE(relative_error(stats.latency_p50_ns, 5'000'000), 0.02) << stats.latency_p50_ns;
  EXPECT_LE(relative_error(stats.latency_p99_ns, 9'900'000), 0.02) << stats.latency_p99_ns;
  EXPECT_EQ(stats.latency_max_ns, 10'000'000u);
  EXPECT_LE(stats.latency_p99_ns, stats.latency_max_ns);

  LatencyHistogram one;
  one.record(123456);
  icom::EndpointStatistics single;
  one.snapshot(single);
  EXPECT_EQ(single.latency_count, 1u);
  EXPECT_LE(single.latency_p50_ns, 123456u);  // never above the maximum
  EXPECT_LE(relative_error(single.latency_p50_ns, 123456), 1.0 / 32);
  EXPECT_EQ(single.latency_p99_ns, single.latency_p50_ns);
  EXPECT_EQ(single.latency_max_ns, 123456u);
}

class ReceiveLatency : public ::testing::TestWithParam<icom::Transport> {
 protected:
  icom::TopicOptions topic(const std::string& name) const {
    icom::TopicOptions options{
        .name = name, .transport = GetParam(), .depth = 4, .policy = icom::Policy::block};
    options.block_timeout = 5s;
    return options;
  }
  icom::Domain domain{icom_test::unique_system("latency")};
};

// A message that waited ~30 ms in the queue reads as ~30 ms; writers record nothing.
TEST_P(ReceiveLatency, SubscriberRecordsTimeInQueue) {
  auto pub = domain.publisher<Pose>(topic("pose"));
  auto sub = domain.subscriber<Pose>(topic("pose"));
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());
  std::this_thread::sleep_for(30ms);
  auto sample = sub.receive(1s);
  ASSERT_TRUE(sample);
  const auto stats = sub.statistics();
  EXPECT_EQ(stats.latency_count, 1u);
  EXPECT_GE(stats.latency_max_ns, 30'000'000u);
  EXPECT_LT(stats.latency_max_ns, 5'000'000'000u);
  EXPECT_GE(stats.latency_p50_ns, 29'000'000u);  // within the 1.6% of its bucket
  EXPECT_EQ(stats.latency_p99_ns, stats.latency_p50_ns);
  EXPECT_EQ(pub.statistics().latency_count, 0u);

  // Fresh messages, taken at once: far below the 30 ms one, the maximum stays.
  for (std::uint64_t i = 2; i <= 100; ++i) {
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}).ok());
    ASSERT_TRUE(sub.receive(1s));
  }
  const auto after = sub.statistics();
  EXPECT_EQ(after.latency_count, 100u);
  EXPECT_EQ(after.messages, 100u);
  EXPECT_LT(after.latency_p50_ns, 10'000'000u);
  EXPECT_LE(after.latency_p50_ns, after.latency_p99_ns);
  EXPECT_EQ(after.latency_max_ns, stats.latency_max_ns);
}

TEST_P(ReceiveLatency, PullerReplierAndRequesterRecord) {
  auto pusher = domain.pusher<Pose>(topic("work"));
  auto puller = domain.puller<Pose>(topic("work"));
  ASSERT_TRUE(pusher.publish(Pose{0, 0, 0, 1}).ok());
  std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(puller.receive(1s));
  EXPECT_EQ(puller.statistics().latency_count, 1u);
  EXPECT_GE(puller.statistics().latency_max_ns, 20'000'000u);
  EXPECT_EQ(pusher.statistics().latency_count, 0u);

  auto replier = domain.replier<Query, Answer>(topic("service"));
  auto requester = domain.requester<Query, Answer>(topic("service"));
  std::thread server([&] {
    auto request = replier.receive(5s);
    ASSERT_TRUE(request);
    std::this_thread::sleep_for(20ms);  // the reply is fresh; the request waited only briefly
    ASSERT_TRUE(replier.reply(*request, Answer{request.value()->value * 2, 0}).ok());
  });
  auto reply = requester.request(Query{21, 0}, 5s);
  server.join();
  ASSERT_TRUE(reply);
  EXPECT_EQ((*reply)->value, 42u);
  EXPECT_EQ(replier.statistics().latency_count, 1u);
  EXPECT_EQ(requester.statistics().latency_count, 1u);
  // The requester's latency is its reply's, published after the 20 ms: not the round trip.
  EXPECT_LT(requester.statistics().latency_max_ns, 20'000'000u);
}

INSTANTIATE_TEST_SUITE_P(Transports, ReceiveLatency,
                         ::testing::Values(icom::Transport::inproc, icom::Transport::shm),
                         [](const auto& param_info) {
                           return std::string(icom::to_string(param_info.param));
                         });

}  // namespace
