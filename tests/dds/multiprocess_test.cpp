// DDS between real processes: over loopback (icom's default configuration), and between two
// network namespaces joined by a veth pair, i.e. two hosts (NamespaceTest, root only).
// Processes are dds_test_peer; every test uses a Cyclone domain id derived from its pid.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "dds_test_support.hpp"
#include "network_namespaces.hpp"
#include "peer_process.hpp"

struct Item {
  std::uint64_t id;
};
ICOM_MESSAGE(Item, "test::Item");

namespace {

using namespace std::chrono_literals;
using dds_test::PeerProcess;

std::string domain_arg() {
  return "domain=" + std::to_string(dds_test::domain_id());
}

// Reads `process` until `count` lines started with `prefix`, for at most `timeout` in all.
bool expect_lines(PeerProcess& process, const std::string& prefix, int count,
                  std::chrono::milliseconds timeout = 15s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int seen = 0;
  while (seen < count) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    auto line = process.line(left);
    if (!line) return false;
    if (line->rfind(prefix, 0) == 0) ++seen;
  }
  return true;
}

// A client loop survives its server being killed and resumes with the restarted one.
void kill_and_resume(const std::vector<std::string>& prefix_server,
                     const std::vector<std::string>& prefix_client,
                     const std::vector<std::string>& args_server,
                     const std::vector<std::string>& args_client) {
  auto command = [](std::vector<std::string> prefix, const std::string& mode,
                    const std::vector<std::string>& args) {
    const bool raw = !prefix.empty();
    if (raw) prefix.push_back(DDS_TEST_PEER);
    prefix.push_back(mode);
    prefix.insert(prefix.end(), args.begin(), args.end());
    return std::make_unique<PeerProcess>(prefix, raw);
  };
  auto server = command(prefix_server, "server", args_server);
  ASSERT_TRUE(expect_lines(*server, "ready", 1, 10s));
  auto client = command(prefix_client, "client", args_client);
  ASSERT_TRUE(expect_lines(*client, "ready", 1, 10s));
  ASSERT_TRUE(expect_lines(*client, "reply ok", 5)) << "no replies across";
  ASSERT_TRUE(expect_lines(*server, "frame ", 5)) << "no frames across";
  server->kill9();
  ASSERT_TRUE(expect_lines(*client, "reply timed out", 1, 15s))
      << "the client should notice the server is gone";
  server = command(prefix_server, "server", args_server);
  ASSERT_TRUE(expect_lines(*server, "ready", 1, 10s));
  ASSERT_TRUE(expect_lines(*client, "reply ok", 5, 20s)) << "the client did not resume";
  ASSERT_TRUE(expect_lines(*server, "frame ", 5)) << "frames did not resume";
}

TEST(DdsProcesses, FramesAndRequestsSurviveAServerRestart) {
  const std::string system = "system=" + dds_test::unique("procs");
  kill_and_resume({}, {}, {domain_arg(), system}, {domain_arg(), system, "bytes=1500000"});
}

// The pusher waits until it has matched both pullers (Pusher::wait_for_readers): a pusher
// gives every message to a puller it has matched already, so one that started pushing before
// it discovered the second puller (a loaded machine) gave everything to the first. The second
// puller starts only after the pusher, so without the wait it would get nothing.
TEST(DdsProcesses, PushPullExactlyOnceAcrossProcesses) {
  const std::string system = "system=" + dds_test::unique("jobs");
  PeerProcess a({"pull", domain_arg(), system});
  ASSERT_TRUE(expect_lines(a, "ready", 1, 10s));
  constexpr int kItems = 400;
  PeerProcess pusher(
      {"push", domain_arg(), system, "count=" + std::to_string(kItems), "pullers=2", "linger_ms=3000"});
  std::this_thread::sleep_for(300ms);  // the pusher is up and has matched `a` by now, mostly
  PeerProcess b({"pull", domain_arg(), system});
  ASSERT_TRUE(expect_lines(b, "ready", 1, 10s));
  ASSERT_TRUE(expect_lines(pusher, "matched 2", 1, 30s)) << "the pusher never matched both pullers";
  std::map<int, int> seen;
  int from[2] = {0, 0};
  PeerProcess* pullers[2] = {&a, &b};
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (static_cast<int>(seen.size()) < kItems && std::chrono::steady_clock::now() < deadline) {
    for (int p = 0; p < 2; ++p) {
      while (auto line = pullers[p]->line(5ms)) {
        if (line->rfind("item ", 0) != 0) continue;
        ++seen[std::stoi(line->substr(5))];
        ++from[p];
      }
    }
  }
  for (int p = 0; p < 2; ++p) {  // late duplicates would show now
    while (auto line = pullers[p]->line(300ms)) {
      if (line->rfind("item ", 0) == 0) ++seen[std::stoi(line->substr(5))];
    }
  }
  EXPECT_EQ(static_cast<int>(seen.size()), kItems);
  for (const auto& [id, times] : seen) EXPECT_EQ(times, 1) << "item " << id;
  EXPECT_GT(from[0], 0);
  EXPECT_GT(from[1], 0);
  EXPECT_EQ(pusher.wait(20s), 0);
}

// Samples that Cyclone itself cannot deserialise (here a sensor_msgs/Image whose frame_id
// length runs past the sample, from another process) never reach the reader's decoder: they
// are counted in the reader's `dropped` all the same (from Cyclone's warning about them).
TEST(DdsProcesses, SamplesCycloneCannotDeserialiseCountAsDropped) {
  const std::string system = dds_test::unique("garbage");
  icom::Domain domain(system, icom::Transport::dds, dds_test::settings());
  icom::TopicOptions options;
  options.name = "garbage/image" + std::to_string(::getpid());
  options.transport = icom::Transport::dds;
  options.ros2 = true;
  options.max_payload = 1u << 20;
  auto sub = domain.subscriber<icom::Frame>(options);
  auto other = domain.subscriber<icom::Frame>(options);  // each reader of the topic counts them
  PeerProcess garbage({"ros-garbage", domain_arg(), "topic=" + options.name, "count=4"});
  ASSERT_TRUE(expect_lines(garbage, "wrote 4", 1, 20s));
  EXPECT_TRUE(dds_test::eventually([&] { return sub.statistics().dropped >= 4; }));
  EXPECT_EQ(sub.statistics().dropped, 4u);
  EXPECT_EQ(other.statistics().dropped, 4u);
  EXPECT_FALSE(sub.receive(100ms));
  auto late = domain.subscriber<icom::Frame>(options);  // counts only what came after it
  EXPECT_EQ(late.statistics().dropped, 0u);
}

// Large frames over the network (not Cyclone's local delivery): published by loan (sent from
// the slot's own memory) and by copy, received by the other process into blocks its one
// subscriber adopts as slots; the peer checks every byte (`frame SEQ SIZE ok`). Sizes on both
// sides of the zero-copy thresholds (16 and 64 KiB), each sent twice, so blocks are reused.
TEST(DdsProcesses, LargeFramesByLoanAndByCopyArriveIntact) {
  const std::string system = dds_test::unique("large");
  icom::Domain domain(system, icom::Transport::dds, dds_test::settings());
  icom::TopicOptions options;
  options.name = "large/frames";
  options.transport = icom::Transport::dds;
  options.policy = icom::Policy::block;  // as the peer's subscriber: every frame
  options.depth = 16;
  options.max_payload = 4u << 20;
  options.block_timeout = 5s;
  auto pub = domain.publisher<icom::Frame>(options);
  PeerProcess remote({"sub", domain_arg(), "system=" + system, "topic=large/frames", "kind=frame"});
  ASSERT_TRUE(expect_lines(remote, "ready", 1, 10s));
  auto send = [&](std::uint64_t sequence, std::size_t size, bool by_loan) {
    const auto byte = [&](std::size_t i) { return static_cast<std::byte>((sequence + i) % 251); };
    if (by_loan) {
      auto loan = pub.loan(size);
      if (!loan) return false;
      loan->header().sequence = sequence;
      auto payload = loan->payload();
      for (std::size_t i = 0; i < size; ++i) payload[i] = byte(i);
      return static_cast<bool>(pub.publish(std::move(*loan)));
    }
    std::vector<std::byte> payload(size);
    for (std::size_t i = 0; i < size; ++i) payload[i] = byte(i);
    icom::FrameHeader header{};
    header.sequence = sequence;
    return static_cast<bool>(pub.publish(header, payload));
  };
  bool matched = false;  // sequence 0: probes until the subscriber has matched
  for (int attempt = 0; attempt < 500 && !matched; ++attempt) {
    ASSERT_TRUE(send(0, 16, false));
    while (auto line = remote.line(20ms)) matched = matched || line->rfind("frame 0 ", 0) == 0;
  }
  ASSERT_TRUE(matched);
  const std::vector<std::size_t> sizes = {1000, 20000, 70000, 1500000, 3u << 20};
  std::map<std::uint64_t, std::size_t> sent;
  std::uint64_t sequence = 0;
  for (int round = 0; round < 2; ++round) {
    for (const auto size : sizes) {
      for (const bool by_loan : {true, false}) {
        ASSERT_TRUE(send(++sequence, size, by_loan)) << sequence;
        sent[sequence] = size;
      }
    }
  }
  std::map<std::uint64_t, std::string> got;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (got.size() < sent.size() && std::chrono::steady_clock::now() < deadline) {
    auto line = remote.line(1s);
    if (!line || line->rfind("frame ", 0) != 0) continue;
    const auto seq = std::stoull(line->substr(6));
    if (seq != 0) got[seq] = *line;
  }
  ASSERT_EQ(got.size(), sent.size()) << "frames missing on the other side";
  for (const auto& [seq, size] : sent) {
    EXPECT_EQ(got[seq], "frame " + std::to_string(seq) + " " + std::to_string(size) + " ok");
  }
}

// ---- bridge_dds: a shm publisher that also writes to DDS -----------------------------------------

icom::TopicOptions bridged_topic(const std::string& name) {
  icom::TopicOptions options;
  options.name = name;
  options.transport = icom::Transport::shm;
  options.bridge_dds = true;
  options.policy = icom::Policy::block;  // every message, on both legs
  options.depth = 16;
  options.max_payload = 4u << 20;
  options.block_timeout = 5s;
  return options;
}

// One message of the bridged topic: id 0 is the warm-up (until the DDS subscriber matched),
// 1 ... count are the ones every subscriber must get. `publish(id)` sends one, `local()` takes
// one from the shm subscriber (its id, or nullopt). The remote prints "<prefix> ID ...".
template <class Publish, class Local>
void bridge_round(PeerProcess& remote, const std::string& prefix, std::uint64_t count, Publish&& publish,
                  Local&& local, std::uint64_t& published) {
  std::vector<std::uint64_t> local_ids;
  std::atomic<bool> stop_reader{false};
  std::thread reader([&] {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (!stop_reader.load() && local_ids.size() < count && std::chrono::steady_clock::now() < deadline) {
      const auto id = local();
      if (id && *id != 0) local_ids.push_back(*id);
    }
  });
  struct Join {  // also when an assertion returns early
    std::thread& thread;
    std::atomic<bool>& stop;
    ~Join() {
      if (thread.joinable()) {
        stop = true;
        thread.join();
      }
    }
  } join_reader{reader, stop_reader};
  bool matched = false;
  for (int attempt = 0; attempt < 500 && !matched; ++attempt) {
    ASSERT_TRUE(publish(0)) << "warm-up publish failed";
    ++published;
    while (auto line = remote.line(20ms)) matched = matched || line->rfind(prefix + " 0", 0) == 0;
  }
  ASSERT_TRUE(matched) << "the DDS subscriber never got the bridged warm-up messages";
  for (std::uint64_t id = 1; id <= count; ++id) {
    ASSERT_TRUE(publish(id)) << "publish " << id;
    ++published;
  }
  std::set<std::uint64_t> remote_ids;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (remote_ids.size() < count && std::chrono::steady_clock::now() < deadline) {
    auto line = remote.line(1s);
    if (!line || line->rfind(prefix + " ", 0) != 0) continue;
    const auto id = std::stoull(line->substr(prefix.size() + 1));
    if (id != 0) remote_ids.insert(id);
    if (prefix == "frame") {
      EXPECT_NE(line->find(" ok"), std::string::npos) << *line;
    }
  }
  reader.join();  // it stops by itself once it has `count` (or after 60 s)
  EXPECT_EQ(remote_ids.size(), count) << "the DDS subscriber in the other process missed messages";
  ASSERT_EQ(local_ids.size(), count) << "the shm subscriber missed messages";
  for (std::uint64_t i = 0; i < count; ++i) EXPECT_EQ(local_ids[i], i + 1) << "shm order";
}

TEST(DdsBridge, ShmPublisherReachesShmAndDdsSubscribersStructs) {
  const std::string system = dds_test::unique("bridge");
  icom::Domain domain(system, icom::Transport::shm, dds_test::settings());
  const auto options = bridged_topic("bridge/items");
  auto pub = domain.publisher<Item>(options);
  auto local = domain.subscriber<Item>(options);  // bridge_dds on a reader changes nothing
  EXPECT_EQ(local.options().transport, icom::Transport::shm);
  PeerProcess remote({"sub", domain_arg(), "system=" + system, "topic=bridge/items", "kind=item"});
  ASSERT_TRUE(expect_lines(remote, "ready", 1, 10s));
  std::uint64_t published = 0;
  bridge_round(
      remote, "item", 300, [&](std::uint64_t id) { return static_cast<bool>(pub.publish(Item{id})); },
      [&]() -> std::optional<std::uint64_t> {
        auto item = local.receive(100ms);
        if (!item) return std::nullopt;
        return (*item)->id;
      },
      published);
  // The composite's statistics are the shm writer's.
  EXPECT_EQ(pub.statistics().messages, published);
  EXPECT_EQ(pub.options().transport, icom::Transport::shm);
}

TEST(DdsBridge, ShmPublisherReachesShmAndDdsSubscribersFrames) {
  const std::string system = dds_test::unique("bridge");
  icom::Domain domain(system, icom::Transport::shm, dds_test::settings());
  const auto options = bridged_topic("bridge/frames");
  auto pub = domain.publisher<icom::Frame>(options);
  auto local = domain.subscriber<icom::Frame>(options);
  PeerProcess remote({"sub", domain_arg(), "system=" + system, "topic=bridge/frames", "kind=frame"});
  ASSERT_TRUE(expect_lines(remote, "ready", 1, 10s));
  constexpr std::size_t kBytes = 300000;  // several DDS fragments
  std::uint64_t published = 0;
  bool local_payload_ok = true;
  bridge_round(
      remote, "frame", 40,
      [&](std::uint64_t id) {
        auto loan = pub.loan(kBytes);  // written in place in the shm slot, bridged from there
        if (!loan) return false;
        loan->header().sequence = id;
        auto payload = loan->payload();
        for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::byte>((id + i) % 251);
        return static_cast<bool>(pub.publish(std::move(*loan)));
      },
      [&]() -> std::optional<std::uint64_t> {
        auto frame = local.receive(100ms);
        if (!frame) return std::nullopt;
        const auto seq = frame->header().sequence;
        const auto payload = frame->payload();
        local_payload_ok = local_payload_ok && payload.size() == kBytes &&
                           payload[kBytes - 1] == static_cast<std::byte>((seq + kBytes - 1) % 251);
        return seq;
      },
      published);
  EXPECT_TRUE(local_payload_ok);
  EXPECT_EQ(pub.statistics().messages, published);
}

// Two "hosts": network namespaces joined by a veth pair (tests/support/network_namespaces.hpp);
// Cyclone in each is bound to its veth end with the other end as its static peer.
std::vector<std::string> dds_args(const test_support::NamespacePair& hosts, int i, const std::string& system) {
  return {domain_arg(), system, "iface=" + hosts.interface(i), "peer=" + hosts.address(1 - i)};
}

TEST(DdsNamespaces, TwoHostsOverVethWithRestart) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  test_support::NamespacePair hosts("icdds", 231);
  ASSERT_TRUE(hosts.ok()) << "could not create the namespaces and the veth pair";
  const std::string system = "system=" + dds_test::unique("hosts");
  auto client_args = dds_args(hosts, 0, system);
  client_args.push_back("bytes=1500000");
  kill_and_resume(hosts.prefix(1), hosts.prefix(0), dds_args(hosts, 1, system), client_args);
}

}  // namespace
