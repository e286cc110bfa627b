// Multi-process tests over shm: real processes (icom_test_peer), including kill -9 at the
// worst moments. After each, the survivors carry on and no segment is left in /dev/shm.

#include <gtest/gtest.h>

#include <set>
#include <thread>

#include "peer_process.hpp"
#include "test_support.hpp"
#include "typed_values.hpp"

namespace {

using namespace std::chrono_literals;
using icom::Errc;
using icom_test::Answer;
using icom_test::PeerProcess;
using icom_test::Pose;
using icom_test::Query;

class MultiProcess : public ::testing::Test {
 protected:
  MultiProcess() : system(icom_test::unique_system("mp")), domain(system) {}
  icom::TopicOptions topic(const std::string& name, icom::Policy policy = icom::Policy::block) const {
    icom::TopicOptions options{.name = name, .transport = icom::Transport::shm, .depth = 4, .policy = policy};
    options.block_timeout = 5s;
    return options;
  }
  std::vector<std::string> peer(const std::string& role, const std::string& name,
                                std::vector<std::string> extra = {}) const {
    std::vector<std::string> args{role, "system=" + system, "topic=" + name};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  std::string system;
  icom::Domain domain;
};

std::uint64_t number_after(const std::string& line) {
  return std::stoull(line.substr(line.find(' ') + 1));
}

TEST_F(MultiProcess, PubSubFromAnotherProcessInOrder) {
  auto sub = domain.subscriber<Pose>(topic("pose"));
  PeerProcess publisher(peer("publish", "pose", {"count=100", "policy=block", "depth=4"}));
  for (std::uint64_t i = 1; i <= 100; ++i) {
    auto sample = sub.receive(10s);
    ASSERT_TRUE(sample) << sample.error().message();
    ASSERT_EQ(sample.value()->id, i);
  }
  EXPECT_EQ(publisher.wait(), 0);
}

// A generated type with strings and sequences, serialised by one process into the segment
// and decoded by the other.
TEST_F(MultiProcess, TypedPubSubFromAnotherProcessInOrder) {
  auto options = topic("typed");
  options.max_payload = 1u << 20;
  auto sub = domain.subscriber<t::Sample>(options);
  PeerProcess publisher(peer("typed_publish", "typed", {"count=50", "policy=block", "depth=4"}));
  for (std::uint64_t i = 1; i <= 50; ++i) {
    auto sample = sub.receive(10s);
    ASSERT_TRUE(sample) << sample.error().message();
    ASSERT_EQ(**sample, icom_test::typed_value(i)) << "message " << i;
  }
  EXPECT_EQ(sub.statistics().dropped, 0u);
  EXPECT_EQ(publisher.wait(), 0);
}

TEST_F(MultiProcess, TypedRequestReplyAcrossProcesses) {
  auto options = topic("typed-rr");
  options.max_payload = 1u << 20;
  PeerProcess replier(peer("typed_reply", "typed-rr", {"count=20", "policy=block", "depth=4"}));
  ASSERT_TRUE(replier.expect("ready"));
  auto requester = domain.requester<t::Sample, t::Sample>(options);
  for (std::uint64_t i = 1; i <= 20; ++i) {
    const t::Sample request = icom_test::typed_value(i * 13);
    auto reply = requester.request(request, 10s);
    ASSERT_TRUE(reply) << reply.error().message();
    EXPECT_EQ(**reply, icom_test::typed_reply(request));
  }
  EXPECT_EQ(replier.wait(), 0);
}

// Latency across processes: both sides' clocks are CLOCK_MONOTONIC (the publisher's maybe
// TSC-interpolated), so a message that waited 50 ms in the queue reads as about 50 ms here.
// The wait starts once the peer says the first 4 are queued, so message 1 waits at least 50 ms
// whatever the load (the bound allows for the interpolation, well under 5 ms).
TEST_F(MultiProcess, LatencyFromAnotherProcess) {
  auto sub = domain.subscriber<Pose>(topic("timed"));
  PeerProcess publisher(
      peer("publish", "timed", {"count=20", "policy=block", "depth=4", "delay_ms=500", "announce=4"}));
  ASSERT_TRUE(publisher.expect("published 4"));
  std::this_thread::sleep_for(50ms);  // the first 4 wait in the queue (block, depth 4)
  for (std::uint64_t i = 1; i <= 20; ++i) {
    auto sample = sub.receive(10s);
    ASSERT_TRUE(sample) << sample.error().message();
    ASSERT_EQ(sample.value()->id, i);
  }
  const auto stats = sub.statistics();
  EXPECT_EQ(stats.latency_count, 20u);
  EXPECT_GE(stats.latency_max_ns, 45'000'000u);
  EXPECT_LT(stats.latency_max_ns, 5'000'000'000u);
  EXPECT_LE(stats.latency_p50_ns, stats.latency_p99_ns);
  EXPECT_LE(stats.latency_p99_ns, stats.latency_max_ns);
  EXPECT_EQ(publisher.wait(), 0);
}

TEST_F(MultiProcess, PubSubToAnotherProcess) {
  auto pub = domain.publisher<Pose>(topic("out"));
  PeerProcess subscriber(peer("subscribe", "out", {"count=20", "policy=block", "depth=4"}));
  ASSERT_TRUE(subscriber.expect("ready"));
  for (std::uint64_t i = 1; i <= 20; ++i) ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}).ok());
  for (std::uint64_t i = 1; i <= 20; ++i) {
    auto got = subscriber.expect("got");
    ASSERT_TRUE(got);
    EXPECT_EQ(number_after(*got), i);
  }
  EXPECT_EQ(subscriber.wait(), 0);
}

// The pullers share one queue: whoever takes first gets the item. Each takes at most one per
// 2 ms, so one alone needs 400 ms for all 200: the other, even on a loaded machine, is
// scheduled long before (with 200 us a descheduled puller could miss the whole run).
TEST_F(MultiProcess, PushPullSharesWorkAcrossProcesses) {
  auto pusher = domain.pusher<Pose>(topic("work"));
  PeerProcess a(peer("pull", "work", {"policy=block", "depth=4", "interval_us=2000", "idle_ms=3000"}));
  PeerProcess b(peer("pull", "work", {"policy=block", "depth=4", "interval_us=2000", "idle_ms=3000"}));
  ASSERT_TRUE(a.expect("ready"));
  ASSERT_TRUE(b.expect("ready"));
  ASSERT_TRUE(pusher.wait_for_readers(2, 10s)) << pusher.readers();
  for (std::uint64_t i = 1; i <= 200; ++i) ASSERT_TRUE(pusher.publish(Pose{0, 0, 0, i}).ok());
  std::multiset<std::uint64_t> all;
  std::size_t per_peer[2] = {0, 0};
  int which = 0;
  for (auto* p : {&a, &b}) {
    while (auto text = p->line(5s)) {
      if (*text == "done") break;
      all.insert(number_after(*text));
      ++per_peer[which];
    }
    ++which;
  }
  ASSERT_EQ(all.size(), 200u);
  for (std::uint64_t i = 1; i <= 200; ++i) EXPECT_EQ(all.count(i), 1u) << i;
  EXPECT_GT(per_peer[0], 0u);
  EXPECT_GT(per_peer[1], 0u);
  EXPECT_EQ(a.wait(), 0);
  EXPECT_EQ(b.wait(), 0);
}

// Writer::readers() counts the readers attached to the channel, in this process and others,
// and wait_for_readers() waits for them (or times out); a reader that leaves is uncounted.
TEST_F(MultiProcess, WritersWaitForReadersOfOtherProcesses) {
  auto pusher = domain.pusher<Pose>(topic("wait-pull"));
  auto publisher = domain.publisher<Pose>(topic("wait-sub"));
  EXPECT_EQ(pusher.readers(), 0u);
  const auto start = std::chrono::steady_clock::now();
  auto none = pusher.wait_for_readers(1, 50ms);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code(), Errc::timeout);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 50ms);
  {
    PeerProcess puller(peer("pull", "wait-pull", {"policy=block", "depth=4", "idle_ms=100000"}));
    PeerProcess subscriber(peer("subscribe", "wait-sub", {"count=1", "policy=block", "depth=4"}));
    ASSERT_TRUE(pusher.wait_for_readers(1, 10s));
    ASSERT_TRUE(publisher.wait_for_readers(1, 10s));
    EXPECT_EQ(pusher.readers(), 1u);
    EXPECT_EQ(publisher.readers(), 1u);
    auto local = domain.puller<Pose>(topic("wait-pull"));
    EXPECT_EQ(pusher.readers(), 2u);
    EXPECT_EQ(publisher.readers(), 1u);  // pullers are not subscribers
    ASSERT_TRUE(publisher.publish(Pose{0, 0, 0, 1}).ok());
    EXPECT_EQ(subscriber.wait(), 0);
    EXPECT_EQ(publisher.readers(), 0u);  // it left
  }
  // Inproc counts alike.
  icom::Domain local_domain(icom_test::unique_system("mp-inproc"), icom::Transport::inproc);
  auto inproc_pusher = local_domain.pusher<Pose>({.name = "w", .transport = icom::Transport::inproc});
  EXPECT_EQ(inproc_pusher.readers(), 0u);
  auto inproc_puller = local_domain.puller<Pose>({.name = "w", .transport = icom::Transport::inproc});
  ASSERT_TRUE(inproc_pusher.wait_for_readers(1, 1s));
  EXPECT_EQ(inproc_pusher.readers(), 1u);
  inproc_pusher.close();
  EXPECT_EQ(inproc_pusher.wait_for_readers(1, 1s).error().code(), Errc::stopped);
}

TEST_F(MultiProcess, RequestReplyAcrossProcessesWithSeveralRequesters) {
  PeerProcess server(peer("reply", "rpc", {"count=40", "depth=4"}));
  ASSERT_TRUE(server.expect("ready"));
  PeerProcess client(peer("request", "rpc", {"count=20", "depth=4"}));
  auto requester = domain.requester<Query, Answer>(topic("rpc", icom::Policy::keep_latest));
  for (std::uint64_t i = 1; i <= 20; ++i) {
    auto reply = requester.request(Query{i, 1}, 5s);
    ASSERT_TRUE(reply) << reply.error().message();
    EXPECT_EQ(reply.value()->value, 2 * i);
    EXPECT_EQ(reply.value()->client, 1u);
  }
  for (std::uint64_t i = 1; i <= 20; ++i) {
    auto got = client.expect("reply");
    ASSERT_TRUE(got);
    EXPECT_EQ(number_after(*got), 2 * i);
  }
  EXPECT_EQ(client.wait(), 0);
  EXPECT_EQ(server.wait(), 0);
}

TEST_F(MultiProcess, KilledPublisherHoldingLoansIsReclaimed) {
  auto options = topic("loans");
  auto sub = domain.subscriber<Pose>(options);
  const std::uint32_t slots = options.depth + options.max_held;
  PeerProcess writer(
      peer("loan_hold", "loans", {"policy=block", "depth=4", "loans=" + std::to_string(slots)}));
  ASSERT_TRUE(writer.expect("loaned"));
  auto pub = domain.publisher<Pose>(options);
  const auto start = std::chrono::steady_clock::now();  // before the killer: it waits >= 100 ms
  std::thread killer([&] {
    std::this_thread::sleep_for(100ms);
    writer.kill9();
  });
  auto loan = pub.loan();  // every slot is loaned by the peer: waits until it dies
  killer.join();
  ASSERT_TRUE(loan) << loan.error().message();
  EXPECT_GE(std::chrono::steady_clock::now() - start, 100ms);
  loan.value()->id = 5;
  ASSERT_TRUE(pub.publish(std::move(*loan)).ok());
  EXPECT_EQ(sub.receive(1s).value()->id, 5u);
}

TEST_F(MultiProcess, KilledPublisherMidStream) {
  auto sub = domain.subscriber<Pose>(topic("stream", icom::Policy::keep_latest));
  PeerProcess writer(peer("publish", "stream", {"count=1000000", "interval_us=100", "depth=4"}));
  ASSERT_TRUE(sub.receive(10s));
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(sub.receive(5s));
  writer.kill9();
  while (sub.receive(50ms)) {
  }
  // A new publisher takes over; the subscriber carries on.
  auto pub = domain.publisher<Pose>(topic("stream", icom::Policy::keep_latest));
  for (int round = 0; round < 10; ++round) {
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 424242}).ok());
    auto sample = sub.receive(1s);
    ASSERT_TRUE(sample) << sample.error().message();
    EXPECT_EQ(sample.value()->id, 424242u);
  }
}

TEST_F(MultiProcess, KilledSubscriberHoldingASampleNoLongerBlocksTheWriter) {
  auto options = topic("held");
  options.depth = 2;
  auto pub = domain.publisher<Pose>(options);
  PeerProcess reader(peer("hold", "held", {"policy=block", "depth=2"}));
  ASSERT_TRUE(reader.expect("ready"));
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());
  ASSERT_TRUE(reader.expect("holding 1"));
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 2}).ok());
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 3}).ok());
  // The queue is full and the peer, which has not read 2, pins it: publish waits...
  const auto start = std::chrono::steady_clock::now();  // before the killer: it waits >= 100 ms
  std::thread killer([&] {
    std::this_thread::sleep_for(100ms);
    reader.kill9();
  });
  EXPECT_TRUE(pub.publish(Pose{0, 0, 0, 4}).ok());  // ...until the peer is dead and reaped
  killer.join();
  EXPECT_GE(std::chrono::steady_clock::now() - start, 100ms);
  for (std::uint64_t i = 5; i < 50; ++i) ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}).ok());
}

TEST_F(MultiProcess, KilledRequesterMidRequest) {
  auto options = topic("rpc-kill", icom::Policy::keep_latest);
  auto replier = domain.replier<Query, Answer>(options);
  PeerProcess client(peer("request_hang", "rpc-kill", {"count=1", "depth=4"}));
  ASSERT_TRUE(client.expect("sent 1"));
  auto request = replier.receive(10s);
  ASSERT_TRUE(request) << request.error().message();
  client.kill9();                                           // waiting for our reply
  EXPECT_TRUE(replier.reply(*request, Answer{1, 1}).ok());  // nobody takes it; reclaimed with the dead peer
  request.value().release();
  // The next requester is served as if nothing happened.
  std::thread server([&] {
    (void)replier.serve([](const Query& q) { return Answer{q.value + 1, q.client}; }, 5s);
  });
  auto requester = domain.requester<Query, Answer>(options);
  auto reply = requester.request(Query{41, 7}, 5s);
  server.join();
  ASSERT_TRUE(reply) << reply.error().message();
  EXPECT_EQ(reply.value()->value, 42u);
}

TEST_F(MultiProcess, NoSegmentLeftAfterCrashAndRecovery) {
  const std::string name = "leak";
  {
    PeerProcess writer(peer("loan_hold", name, {"policy=block", "depth=4"}));
    ASSERT_TRUE(writer.expect("loaned"));
    auto sub = domain.subscriber<Pose>(topic(name));
    writer.kill9();
    auto pub = domain.publisher<Pose>(topic(name));
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());
    EXPECT_TRUE(sub.receive(1s));
  }
  EXPECT_FALSE(icom_test::segment_exists(domain, name));
}

TEST_F(MultiProcess, SegmentOfAKilledRunIsReplaced) {
  const std::string name = "stale";
  {
    PeerProcess writer(peer("publish", name, {"count=3", "delay_ms=100000", "depth=4"}));
    ASSERT_TRUE(writer.expect("done"));
    writer.kill9();  // the only participant: its segment stays behind
  }
  ASSERT_TRUE(icom_test::segment_exists(domain, name));
  {
    // Attaching finds every participant dead: the segment is replaced, its old messages gone.
    auto sub = domain.subscriber<Pose>(topic(name));
    EXPECT_EQ(sub.try_receive().error(), Errc::timeout);
    auto pub = domain.publisher<Pose>(topic(name));
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 9}).ok());
    EXPECT_EQ(sub.receive(1s).value()->id, 9u);
  }
  EXPECT_FALSE(icom_test::segment_exists(domain, name));
}

TEST_F(MultiProcess, StaleSegmentWithOtherOptionsIsReplacedToo) {
  const std::string name = "reshaped";
  {
    PeerProcess writer(peer("publish", name, {"count=1", "delay_ms=100000", "depth=7"}));
    ASSERT_TRUE(writer.expect("done"));
    writer.kill9();
  }
  auto sub = domain.subscriber<Pose>(topic(name));  // depth 4: would mismatch a live topic
  EXPECT_EQ(sub.try_receive().error(), Errc::timeout);
}

TEST_F(MultiProcess, MismatchWithALiveTopicIsRefused) {
  PeerProcess writer(peer("publish", "live", {"count=1", "delay_ms=100000", "depth=7"}));
  ASSERT_TRUE(writer.expect("done"));
  EXPECT_THROW((void)domain.subscriber<Pose>(topic("live")), icom::Error);
  EXPECT_THROW(
      (void)domain.subscriber<Query>({.name = "live", .transport = icom::Transport::shm, .depth = 7}),
      icom::Error);
  writer.kill9();
  // Cleans the killed peer's segment up.
  auto sub = domain.subscriber<Pose>(topic("live"));
}

}  // namespace
