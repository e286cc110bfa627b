// Every pattern on both zero-copy transports, within one process (threads). The shm cases
// use real segments; tests/icom/multiprocess_test.cpp covers separate processes.

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <vector>

#include "icom/shm_names.hpp"
#include "test_support.hpp"

namespace {

using namespace std::chrono_literals;
using icom::Errc;
using icom_test::Answer;
using icom_test::Pose;
using icom_test::Query;

// Endpoints are move-only, as documented: a copy would share the transport's slots and, for a
// reader, compete with its handler thread for the messages.
template <class E>
constexpr bool move_only = !std::is_copy_constructible_v<E> && !std::is_copy_assignable_v<E> &&
                           std::is_nothrow_move_constructible_v<E> && std::is_nothrow_move_assignable_v<E>;
static_assert(move_only<icom::Publisher<Pose>> && move_only<icom::Subscriber<Pose>>);
static_assert(move_only<icom::Pusher<icom::Frame>> && move_only<icom::Puller<icom::Frame>>);
static_assert(move_only<icom::Requester<Query, Answer>> && move_only<icom::Replier<Query, Answer>>);

// A moved-to subscriber keeps the handler: the thread moves with it, and stops with it.
TEST(Endpoints, AHandlerMovesWithItsSubscriber) {
  icom::Domain domain{icom_test::unique_system("moved")};
  icom::TopicOptions options{.name = "moved", .transport = icom::Transport::inproc};
  options.policy = icom::Policy::block;
  auto pub = domain.publisher<Pose>(options);
  std::atomic<int> calls{0};
  icom::Subscriber<Pose> moved;
  {
    auto sub = domain.subscriber<Pose>(options);
    sub.on_message([&](const icom::Sample<Pose>&) { calls.fetch_add(1); });
    moved = std::move(sub);
    EXPECT_FALSE(sub);  // NOLINT(bugprone-use-after-move): empty once moved from, as documented
  }
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (calls.load() < 1 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(calls.load(), 1);
  EXPECT_EQ(moved.try_receive().error(), Errc::closed);  // the handler's
  moved = icom::Subscriber<Pose>{};                      // the handler thread stops here
  (void)pub.publish(Pose{0, 0, 0, 2});
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(calls.load(), 1);
}

class Patterns : public ::testing::TestWithParam<icom::Transport> {
 protected:
  icom::TopicOptions topic(const std::string& name) const {
    return icom::TopicOptions{.name = name, .transport = GetParam()};
  }
  icom::Domain domain{icom_test::unique_system("patterns")};
};

// on_message() on inproc and shm: the endpoint's own thread receives and calls the handler,
// so component code may use it whatever transport the configuration picks.
TEST_P(Patterns, HandlerGetsEveryMessageInOrderIncludingThoseBeforeTheCall) {
  auto options = topic("handled");
  options.policy = icom::Policy::block;
  options.depth = 4;
  auto pub = domain.publisher<Pose>(options);
  auto sub = domain.subscriber<Pose>(options);
  constexpr std::uint64_t count = 200;
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());  // before the handler: handed over too
  std::mutex mutex;
  std::condition_variable done;
  std::vector<std::uint64_t> got;
  std::thread::id handler_thread;
  sub.on_message([&](const icom::Sample<Pose>& sample) {
    const std::scoped_lock lock(mutex);
    handler_thread = std::this_thread::get_id();
    got.push_back(sample->id);
    if (got.size() == count) done.notify_all();
  });
  // receive() is refused from now on, and so is a second handler.
  EXPECT_EQ(sub.try_receive().error(), Errc::closed);
  EXPECT_THROW(sub.on_message([](const icom::Sample<Pose>&) {}), icom::Error);
  for (std::uint64_t i = 2; i <= count; ++i) ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}).ok());
  std::unique_lock lock(mutex);
  ASSERT_TRUE(done.wait_for(lock, 10s, [&] { return got.size() == count; })) << got.size() << " of " << count;
  std::vector<std::uint64_t> expected(count);
  for (std::uint64_t i = 0; i < count; ++i) expected[i] = i + 1;
  EXPECT_EQ(got, expected);
  EXPECT_NE(handler_thread, std::this_thread::get_id());
}

TEST_P(Patterns, HandlerStopsWithTheEndpointAndAThrowLosesOneMessage) {
  auto options = topic("handled-stop");
  options.policy = icom::Policy::block;
  auto pub = domain.publisher<Pose>(options);
  std::atomic<int> calls{0};
  {
    auto sub = domain.subscriber<Pose>(options);
    sub.on_message([&](const icom::Sample<Pose>& sample) {
      calls.fetch_add(1);
      if (sample->id == 1) throw std::runtime_error("first");
    });
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 2}).ok());
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (calls.load() < 2 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
    EXPECT_EQ(calls.load(), 2);  // the throw did not stop the handler thread
  }                              // the subscriber goes: its handler thread is stopped and joined here
  const int seen = calls.load();
  (void)pub.publish(Pose{0, 0, 0, 3});
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(calls.load(), seen);
}

TEST_P(Patterns, PubSubEverySubscriberGetsEveryMessageInOrder) {
  auto options = topic("pose");
  options.policy = icom::Policy::block;
  options.depth = 4;
  auto pub = domain.publisher<Pose>(options);
  auto first = domain.subscriber<Pose>(options);
  auto second = domain.subscriber<Pose>(options);
  constexpr int count = 50;
  std::thread writer([&] {
    for (int i = 1; i <= count; ++i) ASSERT_TRUE(pub.publish(Pose{1.0 * i, 0, 0, std::uint64_t(i)}).ok());
  });
  std::vector<std::uint64_t> got_first, got_second;
  std::thread reader([&] {
    for (int i = 0; i < count; ++i) {
      auto sample = second.receive(5s);
      ASSERT_TRUE(sample) << sample.error().message();
      got_second.push_back(sample.value()->id);
    }
  });
  for (int i = 0; i < count; ++i) {
    auto sample = first.receive(5s);
    ASSERT_TRUE(sample) << sample.error().message();
    got_first.push_back(sample.value()->id);
  }
  writer.join();
  reader.join();
  std::vector<std::uint64_t> expected(count);
  for (int i = 0; i < count; ++i) expected[static_cast<std::size_t>(i)] = static_cast<std::uint64_t>(i + 1);
  EXPECT_EQ(got_first, expected);
  EXPECT_EQ(got_second, expected);
  EXPECT_EQ(pub.statistics().messages, static_cast<std::uint64_t>(count));
  EXPECT_EQ(first.statistics().messages, static_cast<std::uint64_t>(count));
}

TEST_P(Patterns, LoanIsFilledInPlaceAndSharedBySubscribers) {
  auto pub = domain.publisher<Pose>(topic("in-place"));
  auto a = domain.subscriber<Pose>(topic("in-place"));
  auto b = domain.subscriber<Pose>(topic("in-place"));
  auto loan = pub.loan();
  ASSERT_TRUE(loan);
  loan.value()->id = 42;
  const void* where = loan.value().get();
  ASSERT_TRUE(pub.publish(std::move(*loan)).ok());
  auto sa = a.receive(1s);
  auto sb = b.receive(1s);
  ASSERT_TRUE(sa && sb);
  EXPECT_EQ(sa.value()->id, 42u);
  EXPECT_EQ(sb.value()->id, 42u);
  if (GetParam() == icom::Transport::inproc) {
    // Same memory: no copy for any number of subscribers.
    EXPECT_EQ(static_cast<const void*>(sa.value().get()), where);
    EXPECT_EQ(static_cast<const void*>(sb.value().get()), where);
  }
  EXPECT_EQ(sa.value().sequence(), 1u);
}

TEST_P(Patterns, DroppedLoanGivesItsSlotBack) {
  auto options = topic("drop");
  options.policy = icom::Policy::block;
  options.block_timeout = 50ms;
  auto pub = domain.publisher<Pose>(options);
  const std::uint32_t slots = options.depth + options.max_held;
  for (int round = 0; round < 3; ++round) {
    std::vector<icom::Loan<Pose>> loans;
    for (std::uint32_t i = 0; i < slots; ++i) {
      auto loan = pub.loan();
      ASSERT_TRUE(loan) << loan.error().message();
      loans.push_back(std::move(*loan));
    }
    auto extra = pub.loan();
    ASSERT_FALSE(extra);
    EXPECT_EQ(extra.error(), Errc::timeout);
  }  // the loans go back here
}

TEST_P(Patterns, KeepLatestSkipsToTheNewestAndCountsSkips) {
  auto pub = domain.publisher<Pose>(topic("latest"));
  auto sub = domain.subscriber<Pose>(topic("latest"));
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());
  {
    auto sample = sub.receive(1s);
    ASSERT_TRUE(sample);
    EXPECT_EQ(sample.value()->id, 1u);
  }
  for (std::uint64_t i = 2; i <= 10; ++i) ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}).ok());  // never blocks
  auto sample = sub.receive(1s);
  ASSERT_TRUE(sample);
  EXPECT_EQ(sample.value()->id, 10u);
  EXPECT_EQ(sample.value().skipped(), 8u);
  EXPECT_EQ(sub.statistics().skipped, 8u);
  EXPECT_EQ(sub.try_receive().error(), Errc::timeout);
}

TEST_P(Patterns, KeepLatestWriterNeverWaitsForHeldSamples) {
  auto options = topic("held");
  auto pub = domain.publisher<Pose>(options);
  auto sub = domain.subscriber<Pose>(options);
  std::vector<icom::Sample<Pose>> held;
  // The subscriber holds everything it gets: the writer fills the depth + max_held slots, one
  // message each, and is refused (at once, not after a wait) the next one.
  const std::size_t slots = options.depth + options.max_held;
  for (std::uint64_t i = 1; i <= slots; ++i) {
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}).ok()) << "message " << i << " of " << slots;
    auto sample = sub.try_receive();
    ASSERT_TRUE(sample) << "message " << i;
    EXPECT_EQ(sample.value()->id, i);
    held.push_back(std::move(*sample));
  }
  EXPECT_EQ(held.size(), slots);
  const auto start = std::chrono::steady_clock::now();
  const auto refused = pub.publish(Pose{0, 0, 0, slots + 1});
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error(), Errc::would_block);
  EXPECT_LT(std::chrono::steady_clock::now() - start, options.block_timeout) << "keep_latest never waits";
  EXPECT_EQ(pub.statistics().would_block, 1u);
  held.pop_back();  // one slot free again: the writer goes on
  EXPECT_TRUE(pub.publish(Pose{0, 0, 0, slots + 2}).ok());
  EXPECT_EQ(sub.try_receive().value()->id, slots + 2);
}

TEST_P(Patterns, BlockWaitsForTheSlowestSubscriberAndTimesOut) {
  auto options = topic("block");
  options.policy = icom::Policy::block;
  options.depth = 2;
  options.block_timeout = 100ms;
  auto pub = domain.publisher<Pose>(options);
  auto sub = domain.subscriber<Pose>(options);
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 1}).ok());
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 2}).ok());
  const auto start = std::chrono::steady_clock::now();
  auto third = pub.publish(Pose{0, 0, 0, 3});
  const auto waited = std::chrono::steady_clock::now() - start;
  ASSERT_FALSE(third);
  EXPECT_EQ(third.error(), Errc::timeout);
  EXPECT_GE(waited, 90ms);
  EXPECT_LT(waited, 2s);
  // Once the subscriber takes one, the writer goes on; nothing was lost.
  std::thread reader([&] {
    std::this_thread::sleep_for(20ms);
    auto sample = sub.receive(1s);
    ASSERT_TRUE(sample);
    EXPECT_EQ(sample.value()->id, 1u);
  });
  EXPECT_TRUE(pub.publish(Pose{0, 0, 0, 3}).ok());  // waits for the reader, within 100 ms
  reader.join();
  EXPECT_EQ(sub.receive(1s).value()->id, 2u);
  EXPECT_EQ(sub.receive(1s).value()->id, 3u);
}

TEST_P(Patterns, LateJoinerGetsTheLatest) {
  auto pub = domain.publisher<Pose>(topic("late"));
  for (std::uint64_t i = 1; i <= 5; ++i) ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}).ok());
  auto sub = domain.subscriber<Pose>(topic("late"));
  auto sample = sub.receive(1s);
  ASSERT_TRUE(sample);
  EXPECT_EQ(sample.value()->id, 5u);
}

// Every puller reads until a receive times out after the last push, so a message handed out
// twice shows up however late; then each id must have been taken exactly once.
std::vector<std::vector<std::uint64_t>> push_and_drain(icom::Domain& domain,
                                                       const icom::TopicOptions& options, int pullers_count,
                                                       std::uint64_t count) {
  auto pusher = domain.pusher<Pose>(options);
  std::vector<icom::Puller<Pose>> pullers;
  for (int w = 0; w < pullers_count; ++w) pullers.push_back(domain.puller<Pose>(options));
  std::vector<std::vector<std::uint64_t>> got(static_cast<std::size_t>(pullers_count));
  std::atomic<bool> pushed_all{false};
  std::vector<std::thread> workers;
  for (std::size_t w = 0; w < pullers.size(); ++w) {
    workers.emplace_back([&, w] {
      for (;;) {
        const bool after_last_push = pushed_all.load();
        auto sample = pullers[w].receive(300ms);
        if (sample) {
          got[w].push_back(sample.value()->id);
          std::this_thread::sleep_for(100us);  // work, so the others get their share
        } else if (sample.error() != Errc::timeout) {
          ADD_FAILURE() << "puller " << w << ": " << sample.error().message();
          return;
        } else if (after_last_push) {
          return;  // a whole timeout after the last push without a message: drained
        }
      }
    });
  }
  for (std::uint64_t i = 1; i <= count; ++i) {
    auto pushed = pusher.publish(Pose{0, 0, 0, i});
    if (!pushed) {
      ADD_FAILURE() << "push " << i << ": " << pushed.error().message();
      break;
    }
  }
  pushed_all = true;
  for (auto& worker : workers) worker.join();
  return got;
}

// The pullers race: in each round the pusher fills the queue (`depth` items) while they wait,
// then all of them spin on try_receive() at once, every one going for the same oldest items.
// After the last round each drains with receive() until one times out, as above. Rounds stop
// at `count` items or after `budget` (a slow machine, a sanitizer); `count` becomes the number
// pushed.
std::vector<std::vector<std::uint64_t>> push_and_race(icom::Domain& domain, const icom::TopicOptions& options,
                                                      int pullers_count, std::uint64_t& count,
                                                      std::chrono::seconds budget) {
  auto pusher = domain.pusher<Pose>(options);
  std::vector<icom::Puller<Pose>> pullers;
  for (int w = 0; w < pullers_count; ++w) pullers.push_back(domain.puller<Pose>(options));
  std::vector<std::vector<std::uint64_t>> got(static_cast<std::size_t>(pullers_count));
  std::atomic<bool> go{false}, pushed_all{false};
  std::atomic<std::uint64_t> taken{0};
  // Spread over the CPUs this process may use, so that pullers really run at the same time
  // (left to itself the scheduler may stack them on one CPU of a loaded machine for a while).
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  std::vector<int> cpus;
  if (::sched_getaffinity(0, sizeof allowed, &allowed) == 0) {
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
      if (CPU_ISSET(cpu, &allowed)) cpus.push_back(cpu);
    }
  }
  std::vector<std::thread> workers;
  for (std::size_t w = 0; w < pullers.size(); ++w) {
    workers.emplace_back([&, w] {
      if (cpus.size() > 1) {
        cpu_set_t one;
        CPU_ZERO(&one);
        CPU_SET(cpus[w % cpus.size()], &one);
        (void)::pthread_setaffinity_np(::pthread_self(), sizeof one, &one);
      }
      for (;;) {
        const bool after_last_push = pushed_all.load();
        if (!after_last_push && !go.load()) {
          std::this_thread::yield();
          continue;
        }
        auto sample = after_last_push ? pullers[w].receive(300ms) : pullers[w].try_receive();
        if (sample) {
          got[w].push_back(sample.value()->id);
          taken.fetch_add(1);
        } else if (sample.error() != Errc::timeout) {
          ADD_FAILURE() << "puller " << w << ": " << sample.error().message();
          return;
        } else if (after_last_push) {
          return;
        }
      }
    });
  }
  const auto end = std::chrono::steady_clock::now() + budget;
  std::uint64_t pushed_count = 0;
  while (pushed_count < count && std::chrono::steady_clock::now() < end) {
    const std::uint64_t round_end = std::min<std::uint64_t>(count, pushed_count + options.depth);
    while (pushed_count < round_end) {
      if (auto pushed = pusher.publish(Pose{0, 0, 0, pushed_count + 1}); !pushed) {
        ADD_FAILURE() << "push " << pushed_count + 1 << ": " << pushed.error().message();
        break;
      }
      ++pushed_count;
    }
    go = true;
    while (taken.load() < pushed_count && std::chrono::steady_clock::now() < end + 10s)
      std::this_thread::yield();
    go = false;
    if (pushed_count < round_end) break;
  }
  pushed_all = true;
  count = pushed_count;
  for (auto& worker : workers) worker.join();
  return got;
}

// `in_order`: each puller's share is in push order (when the pullers do not race for a slot;
// racing ones may not be, docs/icom.md: the order is restored downstream).
void expect_each_id_once(const std::vector<std::vector<std::uint64_t>>& got, std::uint64_t count,
                         bool in_order) {
  std::vector<int> times(count + 1, 0);
  std::size_t total = 0;
  // Nothing owes each puller a share (a loaded 2-CPU machine may not run one of them at all
  // while the others drain the topic), but with fewer than two takers nothing raced, and a
  // double claim could not have shown.
  const auto takers = std::count_if(got.begin(), got.end(), [](const auto& one) { return !one.empty(); });
  EXPECT_GE(takers, 2) << "only one puller took work: nothing raced";
  for (std::size_t w = 0; w < got.size(); ++w) {
    if (in_order) {
      EXPECT_TRUE(std::is_sorted(got[w].begin(), got[w].end())) << "puller " << w;
    }
    for (const std::uint64_t id : got[w]) {
      ++total;
      if (id >= 1 && id <= count) {
        ++times[id];
      } else {
        ADD_FAILURE() << "puller " << w << " got id " << id << ", never pushed";
      }
    }
  }
  int wrong = 0;
  for (std::uint64_t id = 1; id <= count; ++id) {
    if (times[id] != 1 && ++wrong <= 10) ADD_FAILURE() << "id " << id << " taken " << times[id] << " times";
  }
  EXPECT_EQ(wrong, 0) << "ids not taken exactly once";
  EXPECT_EQ(total, count);
}

TEST_P(Patterns, PushPullDeliversEachMessageToExactlyOnePuller) {
  auto options = topic("work");
  options.policy = icom::Policy::block;
  options.depth = 4;
  options.block_timeout = 10s;
  expect_each_id_once(push_and_drain(domain, options, 3, 200), 200, true);
}

// A claim that two pullers can both win (a store where a compare-exchange belongs) hands the
// same message to both: with every slot contended it happens within a few thousand messages.
TEST_P(Patterns, PushPullExactlyOnceUnderTightSpinContention) {
  auto options = topic("spin");
  options.policy = icom::Policy::block;
  options.depth = 256;
  options.block_timeout = 10s;
  std::uint64_t count = 60000;
  const auto got = push_and_race(domain, options, 4, count, 15s);
  std::cout << "[          ] " << count << " messages raced for\n";
  EXPECT_GE(count, 1000u) << "too few rounds to mean anything";
  expect_each_id_once(got, count, false);
}

TEST_P(Patterns, PushPullKeepLatestDropsTheOldestUnclaimed) {
  auto options = topic("lossy");
  options.depth = 2;
  auto pusher = domain.pusher<Pose>(options);
  auto puller = domain.puller<Pose>(options);
  for (std::uint64_t i = 1; i <= 5; ++i) ASSERT_TRUE(pusher.publish(Pose{0, 0, 0, i}).ok());
  EXPECT_EQ(pusher.statistics().dropped, 3u);
  EXPECT_EQ(puller.receive(1s).value()->id, 4u);
  EXPECT_EQ(puller.receive(1s).value()->id, 5u);
}

TEST_P(Patterns, RequestReplyWithConcurrentRequesters) {
  auto options = topic("service");
  options.depth = 4;
  options.block_timeout = 5s;
  auto replier = domain.replier<Query, Answer>(options);
  std::atomic<bool> serving{true};
  std::thread server([&] {
    while (serving.load()) {
      (void)replier.serve([](const Query& q) { return Answer{q.value * 2, q.client}; }, 20ms);
    }
  });
  std::vector<std::thread> clients;
  std::atomic<int> good{0};
  for (std::uint64_t c = 0; c < 3; ++c) {
    clients.emplace_back([&, c] {
      auto requester = domain.requester<Query, Answer>(options);
      for (std::uint64_t i = 0; i < 50; ++i) {
        auto reply = requester.request(Query{i, c}, 5s);
        ASSERT_TRUE(reply) << reply.error().message();
        EXPECT_EQ(reply.value()->value, i * 2);
        EXPECT_EQ(reply.value()->client, c);
        ++good;
      }
    });
  }
  for (auto& client : clients) client.join();
  serving = false;
  server.join();
  EXPECT_EQ(good.load(), 150);
}

TEST_P(Patterns, RequestWithoutReplierTimesOut) {
  auto requester = domain.requester<Query, Answer>(topic("nobody"));
  const auto start = std::chrono::steady_clock::now();
  auto reply = requester.request(Query{1, 0}, 100ms);
  ASSERT_FALSE(reply);
  EXPECT_EQ(reply.error(), Errc::timeout);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 2s);
  // The request was withdrawn: a replier arriving later finds nothing stale.
  auto replier = domain.replier<Query, Answer>(topic("nobody"));
  EXPECT_EQ(replier.try_receive().error(), Errc::timeout);
}

// A request that times out after the replier took it is answered late; the next request must
// get its own reply, not that stale one (tests/dds/patterns_test.cpp has the same for DDS).
TEST_P(Patterns, SlowReplyTimesOutAndIsNotMistakenForTheNext) {
  auto options = topic("slow");
  auto replier = domain.replier<Query, Answer>(options);
  auto requester = domain.requester<Query, Answer>(options);
  std::atomic<bool> taken{false}, release{false}, stale_sent{false}, stop{false};
  std::thread server([&] {
    std::optional<icom::Request<Query>> first;  // one of the requests for 1, held until it timed out
    while (!first && !stop.load()) {
      if (auto request = replier.receive(20ms)) first.emplace(std::move(*request));
    }
    if (!first) return;
    taken = true;
    while (!release.load() && !stop.load()) std::this_thread::sleep_for(1ms);
    EXPECT_TRUE(replier.reply(*first, Answer{(*first)->value, 7}).ok());
    stale_sent = true;
    while (!stop.load()) {
      (void)replier.serve([](const Query& q) { return Answer{q.value, q.client}; }, 20ms);
    }
  });
  struct Join {
    std::atomic<bool>& stop;
    std::thread& thread;
    ~Join() {
      stop = true;
      thread.join();
    }
  } join{stop, server};
  // A request nobody took is withdrawn at its timeout (and never answered): ask until the
  // replier holds one.
  for (int attempt = 0; attempt < 200 && !taken.load(); ++attempt) {
    auto slow = requester.request(Query{1, 0}, 50ms);
    ASSERT_FALSE(slow) << "the replier answers only once released";
    ASSERT_EQ(slow.error(), Errc::timeout);
  }
  ASSERT_TRUE(taken.load()) << "the replier took none of the requests in 200 tries";
  release = true;
  ASSERT_TRUE(icom_test::eventually([&] { return stale_sent.load(); })) << "the late reply was not sent";
  for (std::uint64_t value = 2; value <= 3; ++value) {
    auto next = requester.request(Query{value, 0}, 10s);
    ASSERT_TRUE(next) << next.error().message();
    EXPECT_EQ(next.value()->value, value) << "a stale reply was taken for the current request";
    EXPECT_EQ(next.value()->client, 0u);
  }
}

TEST_P(Patterns, ShutdownWakesBlockedReceiversAndWriters) {
  auto options = topic("stop");
  options.policy = icom::Policy::block;
  options.depth = 1;
  options.block_timeout = 30s;
  auto sub = domain.subscriber<Pose>(options);
  auto pub = domain.publisher<Pose>(options);
  auto puller = domain.puller<Pose>(topic("stop-work"));
  ASSERT_TRUE(pub.publish(Pose{}).ok());  // fills the queue: the next publish waits
  std::atomic<int> stopped{0};
  std::thread publisher([&] {
    auto result = pub.publish(Pose{});
    EXPECT_EQ(result.error(), Errc::stopped);
    ++stopped;
  });
  std::thread puller_thread([&] {
    auto result = puller.receive(30s);
    EXPECT_EQ(result.error(), Errc::stopped);
    ++stopped;
  });
  std::this_thread::sleep_for(50ms);
  const auto start = std::chrono::steady_clock::now();
  domain.shutdown();
  publisher.join();
  puller_thread.join();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 1s);
  EXPECT_EQ(stopped.load(), 2);
  EXPECT_EQ(sub.receive(10s).error(), Errc::stopped);
  EXPECT_THROW((void)domain.subscriber<Pose>(options), icom::Error);
}

TEST_P(Patterns, CloseStopsOneEndpoint) {
  auto sub = domain.subscriber<Pose>(topic("close"));
  std::thread closer([&] {
    std::this_thread::sleep_for(30ms);
    sub.close();
  });
  EXPECT_EQ(sub.receive(10s).error(), Errc::stopped);
  closer.join();
}

TEST_P(Patterns, EveryWaitStrategyDelivers) {
  for (auto strategy : {icom::WaitStrategy::block, icom::WaitStrategy::spin_then_block, icom::WaitStrategy::busy_poll}) {
    auto options = topic("wait-" + std::string(icom::to_string(strategy)));
    options.wait = strategy;
    options.policy = icom::Policy::block;
    auto pub = domain.publisher<Pose>(options);
    auto sub = domain.subscriber<Pose>(options);
    std::thread writer([&] {
      for (std::uint64_t i = 1; i <= 20; ++i) {
        std::this_thread::sleep_for(200us);
        ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}).ok());
      }
    });
    for (std::uint64_t i = 1; i <= 20; ++i) {
      auto sample = sub.receive(5s);
      ASSERT_TRUE(sample) << sample.error().message();
      EXPECT_EQ(sample.value()->id, i);
    }
    writer.join();
    EXPECT_EQ(sub.receive(1ms).error(), Errc::timeout);
  }
}

TEST_P(Patterns, FramesCarryHeaderAndVariablePayload) {
  auto options = topic("frames");
  options.max_payload = 64 * 1024;
  auto pub = domain.publisher<icom::Frame>(options);
  auto sub = domain.subscriber<icom::Frame>(options);
  auto loan = pub.loan(1000);
  ASSERT_TRUE(loan);
  auto& header = loan.value().header();
  header.width = 40;
  header.height = 25;
  header.stride = 40;
  header.pixel_format = icom::PixelFormat::gray8;
  header.sequence = 77;
  for (std::size_t i = 0; i < 1000; ++i) loan.value().payload()[i] = static_cast<std::byte>(i & 0xff);
  ASSERT_TRUE(pub.publish(std::move(*loan)).ok());
  auto sample = sub.receive(1s);
  ASSERT_TRUE(sample);
  EXPECT_EQ(sample.value().header().width, 40u);
  EXPECT_EQ(sample.value().header().sequence, 77u);
  EXPECT_EQ(sample.value().header().pixel_format, icom::PixelFormat::gray8);
  ASSERT_EQ(sample.value().payload().size(), 1000u);
  EXPECT_EQ(sample.value().payload()[999], static_cast<std::byte>(999 & 0xff));

  // A smaller frame in the same slots, copied in this time; and one that is too large.
  const std::vector<std::byte> small(10, std::byte{7});
  ASSERT_TRUE(pub.publish(icom::FrameHeader{.width = 10}, small).ok());
  auto second = sub.receive(1s);
  ASSERT_TRUE(second);
  EXPECT_EQ(second.value().payload().size(), 10u);
  EXPECT_EQ(pub.loan(64 * 1024 + 1).error(), Errc::too_large);
  auto resized = pub.loan(100);
  ASSERT_TRUE(resized);
  EXPECT_TRUE(resized.value().resize(50));
  EXPECT_EQ(resized.value().capacity(), 64u * 1024);
  EXPECT_FALSE(resized.value().resize(64 * 1024 + 1));
  ASSERT_TRUE(pub.publish(std::move(*resized)).ok());
  EXPECT_EQ(sub.receive(1s).value().payload().size(), 50u);
}

TEST_P(Patterns, TypeMismatchIsRefusedWithBothNames) {
  auto pub = domain.publisher<Pose>(topic("typed"));
  try {
    (void)domain.subscriber<Query>(topic("typed"));
    FAIL() << "no exception";
  } catch (const icom::Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("icom_test::Pose"), std::string::npos) << message;
    EXPECT_NE(message.find("icom_test::Query"), std::string::npos) << message;
    EXPECT_NE(message.find("typed"), std::string::npos) << message;
  }
  EXPECT_THROW((void)domain.puller<Pose>(topic("typed")), icom::Error);  // another pattern
}

TEST_P(Patterns, TwoDomainsDoNotCross) {
  icom::Domain other(icom_test::unique_system("other"));
  auto pub = domain.publisher<Pose>(topic("shared-name"));
  auto sub = other.subscriber<Pose>(topic("shared-name"));
  ASSERT_TRUE(pub.publish(Pose{}).ok());
  EXPECT_EQ(sub.receive(20ms).error(), Errc::timeout);
}

TEST_P(Patterns, SamplesMayOutliveTheirEndpoint) {
  icom::Sample<Pose> kept;
  {
    auto pub = domain.publisher<Pose>(topic("outlive"));
    auto sub = domain.subscriber<Pose>(topic("outlive"));
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 9}).ok());
    kept = std::move(*sub.receive(1s));
  }
  EXPECT_EQ(kept->id, 9u);
}

INSTANTIATE_TEST_SUITE_P(Transports, Patterns, ::testing::Values(icom::Transport::inproc, icom::Transport::shm),
                         [](const auto& param_info) { return std::string(icom::to_string(param_info.param)); });

TEST(Shm, LastEndpointRemovesTheSegment) {
  icom::Domain domain(icom_test::unique_system("cleanup"));
  const icom::TopicOptions options{.name = "gone", .transport = icom::Transport::shm};
  {
    auto pub = domain.publisher<Pose>(options);
    EXPECT_TRUE(icom_test::segment_exists(domain, "gone"));
    auto sub = domain.subscriber<Pose>(options);
  }
  EXPECT_FALSE(icom_test::segment_exists(domain, "gone"));
}

TEST(Shm, SegmentNameIsScopedAndSanitised) {
  icom::Domain domain("my system");
  const std::string name = domain.segment_name("stereo/raw frames");
  const std::string prefix = icom::shm_directory() + "/icom." + std::to_string(::geteuid()) + ".my_system.";
  EXPECT_EQ(name.rfind(prefix, 0), 0u) << name;
  EXPECT_NE(name.find(".stereo_raw_frames."), std::string::npos) << name;
  EXPECT_EQ(name, icom::shm_segment_path("my system", "stereo/raw frames"));
  EXPECT_NE(icom::shm_segment_path("my.system", "stereo/raw frames"), name);  // sanitised alike, hashed apart
  EXPECT_NE(domain.segment_name("a/b"), domain.segment_name("a_b"));
  EXPECT_LT(domain.segment_name(std::string(200, 'x')).size(), icom::shm_directory().size() + 200u);
}

}  // namespace
