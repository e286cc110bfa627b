// DDS transport in one test process: two icom Domains are two Cyclone participants, so every
// message crosses Cyclone's serialisation and the decoder as between hosts (over loopback
// when the participants are in different processes: tests/dds/multiprocess_test.cpp).

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <dds/dds.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <numeric>
#include <set>
#include <thread>
#include <vector>

#include "dds/decode.hpp"
#include "dds_test_support.hpp"
#include "foreign_peer.hpp"
#include "icom_dds.h"
#include "icom_dds_v1.h"

struct Pose {
  double x, y, theta;
  std::uint64_t n;
};
ICOM_MESSAGE(Pose, "test::Pose");
struct Query {
  std::int64_t a, b;
};
ICOM_MESSAGE(Query, "test::Query");
struct Sum {
  std::int64_t value;
  std::uint64_t who;
};
ICOM_MESSAGE(Sum, "test::Sum");
struct Item {
  std::uint64_t id;
};
ICOM_MESSAGE(Item, "test::Item");

namespace {

using namespace std::chrono_literals;
using dds_test::eventually;
using dds_test::foreign_peer;
using dds_test::make_domain;
using dds_test::pattern_bytes;
using dds_test::topic;
using dds_test::unique;


TEST(DdsOptions, TopicKeys) {
  icom::TopicOptions options{.name = "t"};
  icom::set_option(options, "transport", "dds");
  icom::set_option(options, "reliability", "best_effort");
  icom::set_option(options, "durability", "transient_local");
  icom::set_option(options, "deadline", "100ms");
  icom::set_option(options, "ros2", "true");
  icom::set_option(options, "ros2_frame_id", "camera");
  EXPECT_EQ(options.transport, icom::Transport::dds);
  EXPECT_EQ(options.reliability, icom::Reliability::best_effort);
  EXPECT_EQ(options.durability, icom::Durability::transient_local);
  EXPECT_EQ(options.deadline, 100ms);
  EXPECT_TRUE(options.ros2);
  EXPECT_EQ(options.ros2_frame_id, "camera");
  icom::set_option(options, "dds_type", "icom");
  EXPECT_FALSE(options.ros2);
  icom::set_option(options, "dds_type", "sensor_msgs/Image");
  EXPECT_TRUE(options.ros2);
  EXPECT_THROW(icom::set_option(options, "durability", "persistent"), icom::Error);
  EXPECT_THROW(icom::set_option(options, "dds_type", "std_msgs/String"), icom::Error);
  EXPECT_NE(std::string(icom::option_keys()).find("durability"), std::string::npos);
}

// The UDP sockets of this process, as the kernel sees them: address, port and the device a
// socket is bound to ("" for none), for every IPv4 and IPv6 UDP socket.
struct UdpSocket {
  std::string address;
  unsigned port = 0;
  std::string device;
};
std::vector<UdpSocket> udp_sockets_of_this_process() {
  std::vector<UdpSocket> found;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) {
    const int fd = std::atoi(entry.path().filename().c_str());
    int type = 0;
    socklen_t size = sizeof type;
    if (::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &size) != 0 || type != SOCK_DGRAM) continue;
    sockaddr_storage bound{};
    size = sizeof bound;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &size) != 0) continue;
    UdpSocket found_socket;
    char text[INET6_ADDRSTRLEN] = {};
    if (bound.ss_family == AF_INET) {
      const auto& v4 = reinterpret_cast<const sockaddr_in&>(bound);
      ::inet_ntop(AF_INET, &v4.sin_addr, text, sizeof text);
      found_socket.port = ntohs(v4.sin_port);
    } else if (bound.ss_family == AF_INET6) {
      const auto& v6 = reinterpret_cast<const sockaddr_in6&>(bound);
      ::inet_ntop(AF_INET6, &v6.sin6_addr, text, sizeof text);
      found_socket.port = ntohs(v6.sin6_port);
    } else {
      continue;
    }
    found_socket.address = text;
    char device[IFNAMSIZ + 1] = {};
    size = IFNAMSIZ;
    if (::getsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, device, &size) == 0) found_socket.device = device;
    found.push_back(found_socket);
  }
  return found;
}

// "Loopback only" holds for receiving too: Cyclone 0.10 binds its unicast receive sockets to
// 0.0.0.0 whatever its interfaces, so icom binds them to the interface's device; no socket of
// the process receives from another interface (bound to a loopback address, or to device lo).
TEST(DdsOptions, ReceiveSocketsOnlyOnTheConfiguredInterface) {
  const char* saved = std::getenv("CYCLONEDDS_URI");
  const std::string saved_value = saved ? saved : "";
  ::unsetenv("CYCLONEDDS_URI");
  auto check = [](const std::string& what) {
    const auto sockets = udp_sockets_of_this_process();
    std::size_t listening = 0;
    for (const auto& s : sockets) {
      const bool any = s.address == "0.0.0.0" || s.address == "::";
      if (any) ++listening;
      EXPECT_TRUE(!any || s.device == "lo")
          << what << ": UDP socket " << s.address << ":" << s.port << " receives from every interface";
      EXPECT_TRUE(any || s.address.rfind("127.", 0) == 0 || s.address == "::1") << s.address << ":" << s.port;
    }
    EXPECT_GE(listening, 1u) << what << ": Cyclone's unicast receive sockets not found";
  };
  {
    auto domain = make_domain(unique("sockets"));  // icom's default configuration
    auto sub = domain.subscriber<Item>(topic("sockets"));
    check("default configuration");
  }
  {
    auto settings = dds_test::settings((dds_test::domain_id() + 1) % 233);
    icom::set_dds_option(settings, "interfaces", "127.0.0.1");  // an address names the device too
    icom::Domain domain(unique("sockets"), icom::Transport::dds, settings);
    auto sub = domain.subscriber<Item>(topic("sockets"));
    check("interfaces = 127.0.0.1");
  }
  if (saved) ::setenv("CYCLONEDDS_URI", saved_value.c_str(), 1);
}

TEST(DdsOptions, DefaultConfigurationIsLoopbackWithoutMulticast) {
  const char* saved = std::getenv("CYCLONEDDS_URI");
  const std::string saved_value = saved ? saved : "";
  ::unsetenv("CYCLONEDDS_URI");
  const std::string xml = icom::cyclone_config(icom::DdsSettings{});
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<Peer Address=\"127.0.0.1\"/>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<ParticipantIndex>auto</ParticipantIndex>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>"), std::string::npos) << xml;
  // CYCLONEDDS_URI wins over the default, explicit settings win over CYCLONEDDS_URI.
  ::setenv("CYCLONEDDS_URI", "file:///nonexistent.xml", 1);
  EXPECT_EQ(icom::cyclone_config(icom::DdsSettings{}), "");
  icom::DdsSettings two_hosts;
  icom::set_dds_option(two_hosts, "interfaces", "veth0");
  icom::set_dds_option(two_hosts, "peers", "10.1.0.2, 10.1.0.3");
  icom::set_dds_option(two_hosts, "domain_id", "7");
  const std::string remote = icom::cyclone_config(two_hosts);
  EXPECT_NE(remote.find("<NetworkInterface name=\"veth0\"/>"), std::string::npos) << remote;
  EXPECT_NE(remote.find("<Peer Address=\"10.1.0.3\"/>"), std::string::npos) << remote;
  EXPECT_EQ(remote.find("FragmentSize"), std::string::npos) << "off loopback, Cyclone's MTU-sized fragments";
  EXPECT_EQ(icom::dds_domain_id(two_hosts), 7u);
  if (saved)
    ::setenv("CYCLONEDDS_URI", saved_value.c_str(), 1);
  else
    ::unsetenv("CYCLONEDDS_URI");
  EXPECT_THROW(icom::set_dds_option(two_hosts, "domain_id", "233"), icom::Error);
  EXPECT_THROW(icom::set_dds_option(two_hosts, "peers", "10.0.0.1\"/><x"), icom::Error);
  EXPECT_THROW(icom::set_dds_option(two_hosts, "colour", "red"), icom::Error);
}

TEST(DdsPubSub, StructsBetweenParticipants) {
  const auto system = unique("pubsub");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("robot/pose");
  options.depth = 8;
  options.policy = icom::Policy::block;  // KEEP_ALL: every message, in order
  auto sub = b.subscriber<Pose>(options);
  auto pub = a.publisher<Pose>(options);
  // Volatile: publish until the subscriber has matched and sees one.
  std::uint64_t n = 0;
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(Pose{1, 2, 3, ++n}));
    return sub.receive(20ms).ok();
  }));
  for (std::uint64_t i = 0; i < 20; ++i) ASSERT_TRUE(pub.publish(Pose{1.5, 2.5, 0.25, 1000 + i}));
  std::uint64_t expected = 1000;
  while (expected < 1020) {
    auto sample = sub.receive(2s);
    ASSERT_TRUE(sample) << sample.error().message();
    if ((*sample)->n < 1000) continue;
    EXPECT_EQ((*sample)->n, expected);
    EXPECT_EQ((*sample)->x, 1.5);
    EXPECT_GT(sample->sequence(), 0u);
    ++expected;
  }
  EXPECT_GE(sub.statistics().messages, 20u);
  EXPECT_EQ(pub.options().transport, icom::Transport::dds);
}

// Readers record the latency from the writer's source timestamp, handlers as receive(); a
// reader with timestamps = false records none; writers none.
TEST(DdsPubSub, ReadersRecordLatency) {
  const auto system = unique("latency");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("robot/latency");
  options.depth = 64;
  options.policy = icom::Policy::block;
  auto quiet_options = options;
  quiet_options.timestamps = false;
  auto taking = b.subscriber<Pose>(options);
  auto handled = b.subscriber<Pose>(options);
  auto quiet = b.subscriber<Pose>(quiet_options);
  std::atomic<int> calls{0};
  handled.on_message([&](const icom::Sample<Pose>&) { ++calls; });
  auto pub = a.publisher<Pose>(options);
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(Pose{0, 0, 0, 0}));
    return taking.receive(20ms).ok() && quiet.receive(20ms).ok() && calls.load() > 0;
  }));
  while (taking.receive(50ms)) {
  }
  for (std::uint64_t i = 0; i < 20; ++i) ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 100 + i}));
  for (int got = 0; got < 20;) {
    auto sample = taking.receive(2s);
    ASSERT_TRUE(sample) << sample.error().message();
    if ((*sample)->n >= 100) ++got;
  }
  ASSERT_TRUE(eventually([&] { return calls.load() >= 21; }));
  const auto took = taking.statistics();
  EXPECT_GE(took.latency_count, 20u);
  EXPECT_GT(took.latency_p50_ns, 0u);
  EXPECT_LT(took.latency_p50_ns, 1'000'000'000u) << "one host: well under a second";
  EXPECT_GE(took.latency_max_ns, took.latency_p99_ns);
  EXPECT_GE(handled.statistics().latency_count, 20u);
  while (quiet.receive(50ms)) {
  }
  EXPECT_EQ(quiet.statistics().latency_count, 0u);
  EXPECT_GT(quiet.statistics().messages, 0u);
  EXPECT_EQ(pub.statistics().latency_count, 0u);
}

TEST(DdsPubSub, FramesLargerThanADatagram) {
  const auto system = unique("frames");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("camera/raw");
  options.max_payload = 10u << 20;
  options.policy = icom::Policy::block;
  options.depth = 4;
  auto sub = b.subscriber<icom::Frame>(options);
  auto pub = a.publisher<icom::Frame>(options);
  ASSERT_TRUE(eventually([&] {
    icom::FrameHeader header{};
    EXPECT_TRUE(pub.publish(header, {}));
    return sub.receive(20ms).ok();
  }));
  for (const std::size_t size : {std::size_t{64}, std::size_t{4096}, std::size_t{65536}, std::size_t{1500000},
                                 std::size_t{9u << 20}}) {
    const auto payload = pattern_bytes(size, static_cast<std::uint8_t>(size));
    auto loan = pub.loan(size);
    ASSERT_TRUE(loan) << loan.error().message();
    const std::uint32_t width = size >= 4096 ? 1024 : 16;
    loan->header().width = width;
    loan->header().height = static_cast<std::uint32_t>(size / width);
    loan->header().stride = width;
    loan->header().pixel_format = icom::PixelFormat::gray8;
    loan->header().sequence = size;
    loan->header().timestamp_ns = 42;
    std::memcpy(loan->payload().data(), payload.data(), size);
    auto published = pub.publish(std::move(*loan));
    ASSERT_TRUE(published) << published.error().message();
    icom::Result<icom::FrameSample> sample(icom::Errc::timeout);
    do {
      sample = sub.receive(5s);
      ASSERT_TRUE(sample) << sample.error().message();
    } while (sample->header().sequence == 0);  // the matching probes
    EXPECT_EQ(sample->header().sequence, size);
    EXPECT_EQ(sample->header().timestamp_ns, 42);
    EXPECT_EQ(sample->header().payload_size, size);
    ASSERT_EQ(sample->payload().size(), size);
    EXPECT_EQ(std::memcmp(sample->payload().data(), payload.data(), size), 0);
  }
}

TEST(DdsPubSub, TransientLocalLateJoinerGetsHistory) {
  const auto system = unique("late");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("config");
  options.durability = icom::Durability::transient_local;
  options.depth = 3;
  auto pub = a.publisher<Pose>(options);
  for (std::uint64_t i = 1; i <= 5; ++i) ASSERT_TRUE(pub.publish(Pose{0, 0, 0, i}));
  auto sub = b.subscriber<Pose>(options);  // after the fact
  std::vector<std::uint64_t> got;
  while (got.size() < 3) {
    auto sample = sub.receive(5s);
    ASSERT_TRUE(sample) << sample.error().message();
    got.push_back((*sample)->n);
  }
  EXPECT_EQ(got, (std::vector<std::uint64_t>{3, 4, 5}));
}

TEST(DdsPubSub, ShutdownWakesReceive) {
  auto a = make_domain(unique("stop"));
  auto sub = a.subscriber<Pose>(topic("quiet"));
  std::thread stopper([&] {
    std::this_thread::sleep_for(50ms);
    a.shutdown();
  });
  const auto start = std::chrono::steady_clock::now();
  auto sample = sub.receive(10s);
  stopper.join();
  ASSERT_FALSE(sample);
  EXPECT_EQ(sample.error().code(), icom::Errc::stopped);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
}

// ---- on_message(): the handler in Cyclone's receive thread -------------------------------

TEST(DdsHandler, EveryMessageInOrderAlsoThoseReceivedBefore) {
  const auto system = unique("handler");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("robot/pose");
  options.depth = 8;
  options.policy = icom::Policy::block;
  auto sub = b.subscriber<Pose>(options);
  auto pub = a.publisher<Pose>(options);
  std::uint64_t n = 0;
  ASSERT_TRUE(eventually([&] {  // matched: the subscriber sees one
    EXPECT_TRUE(pub.publish(Pose{1, 2, 3, ++n}));
    return sub.receive(20ms).ok();
  }));
  // Sent before the handler exists (received before it or not, whatever the load): handed
  // over by on_message(), in order, before the ones sent after it.
  for (std::uint64_t i = 0; i < 5; ++i) ASSERT_TRUE(pub.publish(Pose{0.5, 0, 0, 1000 + i}));
  std::mutex mutex;
  std::vector<std::uint64_t> seen;
  sub.on_message([&](const icom::Sample<Pose>& sample) {
    std::lock_guard lock(mutex);
    if (sample->n >= 1000) seen.push_back(sample->n);
    EXPECT_EQ(sample->x, 0.5);
  });
  EXPECT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return seen.size() == 5;
  }));
  for (std::uint64_t i = 5; i < 25; ++i) ASSERT_TRUE(pub.publish(Pose{0.5, 0, 0, 1000 + i}));
  ASSERT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return seen.size() >= 25;
  }));
  std::lock_guard lock(mutex);
  std::vector<std::uint64_t> expected(25);
  std::iota(expected.begin(), expected.end(), 1000u);
  EXPECT_EQ(seen, expected);
  // receive() is the handler's now; one handler per endpoint.
  auto taken = sub.try_receive();
  ASSERT_FALSE(taken);
  EXPECT_EQ(taken.error().code(), icom::Errc::closed);
  EXPECT_THROW(sub.on_message([](const icom::Sample<Pose>&) {}), icom::Error);
  EXPECT_GE(sub.statistics().messages, 26u);
}

TEST(DdsHandler, EchoFromTheHandler) {
  const auto system = unique("echo");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("ping");
  options.policy = icom::Policy::block;
  options.max_payload = 1 << 20;
  auto echo_options = options;
  echo_options.name = "pong";
  auto ping_sub = b.subscriber<icom::Frame>(options);
  auto pong_pub = b.publisher<icom::Frame>(echo_options);
  ping_sub.on_message([&](const icom::FrameSample& frame) {
    EXPECT_TRUE(pong_pub.publish(frame.header(), frame.payload()));  // dds_write from the listener
  });
  auto ping_pub = a.publisher<icom::Frame>(options);
  auto pong_sub = a.subscriber<icom::Frame>(echo_options);
  icom::FrameHeader header{};
  header.user_tag = 7;
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(ping_pub.publish(header, pattern_bytes(16, 1)));
    return pong_sub.receive(20ms).ok();
  }));
  for (std::uint64_t i = 1; i <= 10; ++i) {
    const auto payload = pattern_bytes(1000 * i + 300000 * (i % 2), static_cast<std::uint8_t>(i));
    header.sequence = 5000 + i;
    ASSERT_TRUE(ping_pub.publish(header, payload));
    for (;;) {
      auto echo = pong_sub.receive(5s);
      ASSERT_TRUE(echo) << echo.error().message();
      if (echo->header().sequence != header.sequence) continue;  // a late warm-up echo
      EXPECT_EQ(echo->header().user_tag, 7u);
      ASSERT_EQ(echo->payload().size(), payload.size());
      EXPECT_TRUE(std::equal(payload.begin(), payload.end(), echo->payload().begin()));
      break;
    }
  }
}

TEST(DdsHandler, ThrowingHandlerIsCounted) {
  const auto system = unique("throwing");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("robot/pose");
  options.policy = icom::Policy::block;
  auto sub = b.subscriber<Pose>(options);
  auto pub = a.publisher<Pose>(options);
  std::atomic<std::uint64_t> calls{0};
  sub.on_message([&](const icom::Sample<Pose>& sample) {
    calls.fetch_add(1);
    if (sample->n % 2 == 0) throw std::runtime_error("even");
  });
  std::uint64_t n = 0;
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(Pose{0, 0, 0, ++n}));
    return calls.load() >= 4;
  }));
  EXPECT_TRUE(eventually([&] { return sub.statistics().dropped >= 2; }));
}

// ---- bridge_dds ---------------------------------------------------------------------------

TEST(DdsBridge, OptionKeyAndRefusedPatterns) {
  icom::TopicOptions options{.name = "t"};
  EXPECT_FALSE(options.bridge_dds);
  icom::set_option(options, "bridge_dds", "true");
  EXPECT_TRUE(options.bridge_dds);
  icom::set_option(options, "bridge_dds", "off");
  EXPECT_FALSE(options.bridge_dds);
  EXPECT_THROW(icom::set_option(options, "bridge_dds", "maybe"), icom::Error);
  EXPECT_NE(std::string(icom::option_keys()).find("bridge_dds"), std::string::npos);

  icom::Domain domain(unique("bridge-refused"), icom::Transport::inproc, dds_test::settings());
  icom::TopicOptions bridged{.name = "jobs", .transport = icom::Transport::inproc};
  bridged.bridge_dds = true;
  auto message_of = [](auto&& open) {
    try {
      open();
    } catch (const icom::Error& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  const auto push = message_of([&] { (void)domain.pusher<Item>(bridged); });
  EXPECT_NE(push.find("bridge_dds = true is for PUB-SUB topics, not push_pull"), std::string::npos) << push;
  EXPECT_NE(push.find("'jobs'"), std::string::npos) << push;
  const auto pull = message_of([&] { (void)domain.puller<Item>(bridged); });
  EXPECT_NE(pull.find("bridge_dds"), std::string::npos) << pull;
  const auto request = message_of([&] { (void)domain.requester<Query, Sum>(bridged); });
  EXPECT_NE(request.find("not req_rep"), std::string::npos) << request;
  const auto reply = message_of([&] { (void)domain.replier<Query, Sum>(bridged); });
  EXPECT_NE(reply.find("not req_rep"), std::string::npos) << reply;
}

// An inproc publisher with bridge_dds: its inproc subscriber reads the loaned slot itself (zero
// copy), a `dds` subscriber of another Domain gets the same messages over Cyclone.
TEST(DdsBridge, InprocPublisherAlsoPublishesOverDds) {
  const auto system = unique("bridge-inproc");
  icom::Domain local_domain(system, icom::Transport::inproc, dds_test::settings());
  auto remote_domain = make_domain(system);
  icom::TopicOptions options{.name = "robot/pose", .transport = icom::Transport::automatic};
  options.policy = icom::Policy::block;
  options.depth = 8;
  options.bridge_dds = true;
  auto pub = local_domain.publisher<Pose>(options);
  auto local = local_domain.subscriber<Pose>(options);
  auto remote_options = options;
  remote_options.transport = icom::Transport::dds;
  auto remote = remote_domain.subscriber<Pose>(remote_options);
  EXPECT_EQ(pub.options().transport, icom::Transport::inproc);
  EXPECT_TRUE(pub.options().bridge_dds);
  std::uint64_t n = 0;
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(Pose{0, 0, 0, ++n}));
    while (local.try_receive()) {
    }
    return remote.receive(20ms).ok();
  }));
  while (remote.try_receive()) {
  }
  for (std::uint64_t i = 0; i < 6; ++i) {
    auto loan = pub.loan();
    ASSERT_TRUE(loan);
    **loan = Pose{0.5, 1.5, 2.5, 100 + i};
    const Pose* slot = loan->get();
    ASSERT_TRUE(pub.publish(std::move(*loan)));
    auto mine = local.receive(1s);
    ASSERT_TRUE(mine) << mine.error().message();
    EXPECT_EQ(mine->get(), slot) << "inproc reads the loaned slot itself";
    EXPECT_EQ((*mine)->n, 100 + i);
  }
  for (std::uint64_t i = 0; i < 6; ++i) {
    auto theirs = remote.receive(2s);
    ASSERT_TRUE(theirs) << theirs.error().message();
    EXPECT_EQ((*theirs)->n, 100 + i);
    EXPECT_EQ((*theirs)->theta, 2.5);
  }
  EXPECT_EQ(pub.statistics().messages, n + 6);
  // Shutdown closes both legs.
  local_domain.shutdown();
  EXPECT_TRUE(pub.closed());
  EXPECT_EQ(pub.publish(Pose{}).error().code(), icom::Errc::stopped);
}

// A bridged writer without any DDS reader publishes locally as usual.
TEST(DdsBridge, WithoutRemoteReadersOnlyTheLocalLegWorks) {
  icom::Domain domain(unique("bridge-alone"), icom::Transport::inproc, dds_test::settings());
  icom::TopicOptions options{.name = "alone", .transport = icom::Transport::inproc};
  options.bridge_dds = true;
  auto pub = domain.publisher<Item>(options);
  auto sub = domain.subscriber<Item>(options);
  for (std::uint64_t i = 1; i <= 3; ++i) {
    ASSERT_TRUE(pub.publish(Item{i}));
    auto item = sub.receive(1s);
    ASSERT_TRUE(item);
    EXPECT_EQ((*item)->id, i);
  }
}

TEST(DdsReqRep, SeveralRequestersEachGetTheirReplies) {
  const auto system = unique("rpc");
  auto server = make_domain(system);
  auto client = make_domain(system);
  auto options = topic("calc");
  auto replier = server.replier<Query, Sum>(options);
  std::atomic<bool> stop{false};
  std::thread serving([&] {
    while (!stop) (void)replier.serve([](const Query& q) { return Sum{q.a + q.b, 0}; }, 50ms);
  });
  constexpr int kRequesters = 3;
  std::vector<std::thread> clients;
  std::atomic<int> good{0};
  for (int r = 0; r < kRequesters; ++r) {
    clients.emplace_back([&, r] {
      auto requester = client.requester<Query, Sum>(options);
      for (int i = 0; i < 20; ++i) {
        auto reply = requester.request(Query{r * 1000, i}, 3s);
        if (!reply) {
          ADD_FAILURE() << reply.error().message();
          continue;
        }
        EXPECT_EQ((*reply)->value, r * 1000 + i);
        ++good;
      }
    });
  }
  for (auto& thread : clients) thread.join();
  stop = true;
  serving.join();
  EXPECT_EQ(good.load(), kRequesters * 20);
}

TEST(DdsReqRep, TimesOutWithoutReplier) {
  auto client = make_domain(unique("lonely"));
  auto options = topic("nobody");
  options.block_timeout = 200ms;
  auto requester = client.requester<Query, Sum>(options);
  const auto start = std::chrono::steady_clock::now();
  auto reply = requester.request(Query{1, 2}, 300ms);
  ASSERT_FALSE(reply);
  EXPECT_EQ(reply.error().code(), icom::Errc::timeout);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 2s);
}

TEST(DdsReqRep, SlowReplyTimesOutAndIsNotMistakenForTheNext) {
  const auto system = unique("slow");
  auto server = make_domain(system);
  auto client = make_domain(system);
  auto options = topic("slow");
  auto replier = server.replier<Query, Sum>(options);
  std::atomic<bool> stop{false};
  std::thread serving([&] {
    while (!stop) {
      (void)replier.serve(
          [](const Query& q) {
            if (q.a == 1) std::this_thread::sleep_for(400ms);
            return Sum{q.a, 0};
          },
          50ms);
    }
  });
  auto requester = client.requester<Query, Sum>(options);
  auto slow = requester.request(Query{1, 0}, 150ms);
  ASSERT_FALSE(slow);
  EXPECT_EQ(slow.error().code(), icom::Errc::timeout);
  std::this_thread::sleep_for(400ms);  // the late reply arrives meanwhile
  auto next = requester.request(Query{2, 0}, 3s);
  ASSERT_TRUE(next) << next.error().message();
  EXPECT_EQ((*next)->value, 2);
  stop = true;
  serving.join();
}

TEST(DdsPushPull, EachItemReachesExactlyOnePuller) {
  const auto system = unique("work");
  auto source = make_domain(system);
  auto worker_a = make_domain(system);
  auto worker_b = make_domain(system);
  auto options = topic("jobs");
  options.policy = icom::Policy::block;
  options.depth = 16;
  options.block_timeout = 5s;
  auto puller_a = worker_a.puller<Item>(options);
  auto puller_b = worker_b.puller<Item>(options);
  auto pusher = source.pusher<Item>(options);
  constexpr std::uint64_t kItems = 300;
  std::mutex mutex;
  std::map<std::uint64_t, int> seen;
  std::atomic<int> per[2] = {0, 0};
  // Once every item was seen, each puller reads on until a receive times out: a duplicate,
  // however late, is counted.
  std::atomic<bool> drain{false};
  auto work = [&](icom::Puller<Item>& puller, int who) {
    for (;;) {
      const bool draining = drain.load();
      auto item = puller.receive(draining ? 500ms : 50ms);
      if (!item) {
        if (draining) return;
        continue;
      }
      std::lock_guard lock(mutex);
      ++seen[(*item)->id];
      ++per[who];
    }
  };
  std::thread ta(work, std::ref(puller_a), 0);
  std::thread tb(work, std::ref(puller_b), 1);
  // Else, on a loaded machine, the pusher may match one puller before the other and give it all.
  ASSERT_TRUE(pusher.wait_for_readers(2, 10s)) << pusher.readers();
  for (std::uint64_t i = 1; i <= kItems; ++i) {
    auto pushed = pusher.publish(Item{i});
    ASSERT_TRUE(pushed) << pushed.error().message();
  }
  ASSERT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return seen.size() == kItems;
  }));
  drain = true;
  ta.join();
  tb.join();
  for (const auto& [id, times] : seen) EXPECT_EQ(times, 1) << "item " << id;
  EXPECT_EQ(seen.size(), kItems);
  EXPECT_GT(per[0].load(), 0);
  EXPECT_GT(per[1].load(), 0);
}

// A pusher counts the pullers it routes to (icom pullers of its type, matched for
// match_grace); a publisher counts its matched readers. wait_for_readers() waits for them.
TEST(DdsPushPull, WritersWaitForTheirReaders) {
  const auto system = unique("waiting");
  auto source = make_domain(system);
  auto worker = make_domain(system);
  auto options = topic("jobs");
  options.policy = icom::Policy::block;
  auto pusher = source.pusher<Item>(options);
  auto publisher = source.publisher<Item>(topic("news"));
  EXPECT_EQ(pusher.readers(), 0u);
  const auto start = std::chrono::steady_clock::now();
  auto none = pusher.wait_for_readers(1, 100ms);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code(), icom::Errc::timeout);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 100ms);
  auto stranger = make_domain(system);
  auto other_type = stranger.puller<Pose>(topic("jobs"));  // matched by DDS, never routed to
  auto puller_a = worker.puller<Item>(options);
  auto puller_b = worker.puller<Item>(options);
  auto subscriber = worker.subscriber<Item>(topic("news"));
  ASSERT_TRUE(pusher.wait_for_readers(2, 10s)) << pusher.readers();
  ASSERT_TRUE(publisher.wait_for_readers(1, 10s));
  std::this_thread::sleep_for(300ms);  // the other type's reader would have matched by now
  EXPECT_EQ(pusher.readers(), 2u);
  EXPECT_EQ(publisher.readers(), 1u);
  {
    auto items = worker.puller<Item>(options);
    ASSERT_TRUE(pusher.wait_for_readers(3, 10s));
  }
  EXPECT_TRUE(dds_test::eventually([&] { return pusher.readers() == 2; }));  // one left
  pusher.close();
  EXPECT_EQ(pusher.wait_for_readers(1, 1s).error().code(), icom::Errc::stopped);
}

TEST(DdsPushPull, KeepLatestWithoutPullerDropsAndCounts) {
  auto source = make_domain(unique("nopull"));
  auto pusher = source.pusher<Item>(topic("void"));
  ASSERT_TRUE(pusher.publish(Item{1}));
  EXPECT_EQ(pusher.statistics().dropped, 1u);
}

TEST(DdsRos2, FramesAsSensorMsgsImage) {
  const auto system = unique("ros");
  auto a = make_domain(system);
  auto b = make_domain(system);
  auto options = topic("camera/image");
  options.ros2 = true;
  options.ros2_frame_id = "cam0";
  options.depth = 4;
  auto sub = b.subscriber<icom::Frame>(options);
  auto pub = a.publisher<icom::Frame>(options);
  const auto payload = pattern_bytes(8 * 6 * 3, 9);
  icom::FrameHeader header{};
  header.width = 8;
  header.height = 6;
  header.stride = 24;
  header.pixel_format = icom::PixelFormat::rgb8;
  header.timestamp_ns = 1'500'000'007;
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(header, payload));
    return sub.receive(20ms).ok();
  }));
  ASSERT_TRUE(pub.publish(header, payload));
  auto sample = sub.receive(2s);
  ASSERT_TRUE(sample) << sample.error().message();
  EXPECT_EQ(sample->header().width, 8u);
  EXPECT_EQ(sample->header().height, 6u);
  EXPECT_EQ(sample->header().stride, 24u);
  EXPECT_EQ(sample->header().pixel_format, icom::PixelFormat::rgb8);
  EXPECT_EQ(sample->header().timestamp_ns, 1'500'000'007);
  ASSERT_EQ(sample->payload().size(), payload.size());
  EXPECT_EQ(std::memcmp(sample->payload().data(), payload.data(), payload.size()), 0);
  // A struct topic cannot be marked ros2.
  EXPECT_THROW((void)a.publisher<Pose>(options), icom::Error);
}

// A ROS 2 image's data is exactly `height` rows of `step` bytes: a frame whose payload holds
// more (a header before the rows, other images after them) is no sensor_msgs/Image that any
// reader would take (icom's refuses it, a ROS node would see the rows shifted), so the writer
// refuses it (Errc::type_mismatch) and says why; the valid one after it arrives.
TEST(DdsRos2, WriterRefusesImagesEveryReaderWouldRefuse) {
  const auto system = unique("ros");
  std::mutex mutex;
  std::vector<std::string> logged;
  auto settings = dds_test::settings();
  settings.log = [&](std::string_view line) {
    std::lock_guard lock(mutex);
    logged.emplace_back(line);
  };
  icom::Domain a(system, icom::Transport::dds, settings);
  auto b = make_domain(system);
  auto options = topic("camera/strict");
  options.ros2 = true;
  options.depth = 4;
  auto sub = b.subscriber<icom::Frame>(options);
  auto pub = a.publisher<icom::Frame>(options);
  icom::FrameHeader header{};
  header.width = 8;
  header.height = 6;
  header.stride = 16;
  header.pixel_format = icom::PixelFormat::gray16;
  const auto image = pattern_bytes(16 * 6, 3);
  const auto more = pattern_bytes(256 + 16 * 6 + 8 * 6, 4);  // a header, the rows, more rows
  auto refused = pub.publish(header, more);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code(), icom::Errc::type_mismatch);
  {
    std::lock_guard lock(mutex);
    ASSERT_EQ(logged.size(), 1u);
    EXPECT_NE(logged[0].find("'camera/strict'"), std::string::npos) << logged[0];
    EXPECT_NE(logged[0].find("step 16 x height 6 = 96 B, data 400 B"), std::string::npos) << logged[0];
  }
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(header, image));
    return sub.receive(20ms).ok();
  }));
  EXPECT_FALSE(pub.publish(header, more));
  ASSERT_TRUE(pub.publish(header, image));
  auto sample = sub.receive(2s);
  ASSERT_TRUE(sample) << sample.error().message();
  EXPECT_EQ(sample->payload().size(), image.size());
  EXPECT_EQ(sub.statistics().dropped, 0u);  // nothing invalid went out
}

// Samples that a broken or hostile peer puts on the wire: written with Cyclone directly onto
// the icom topic, they must be refused (logged, counted in the reader's `dropped`), never
// delivered or crash the reader, and good samples after them still arrive.
TEST(DdsBadInput, MalformedSamplesFromTheNetworkAreRejected) {
  const auto system = unique("hostile");
  std::mutex mutex;
  std::vector<std::string> logged;
  auto settings = dds_test::settings();
  settings.log = [&](std::string_view line) {
    std::lock_guard lock(mutex);
    logged.emplace_back(line);
  };
  icom::Domain domain(system, icom::Transport::dds, settings);
  auto options = topic("camera/bad");
  options.max_payload = 1u << 20;
  options.depth = 16;
  options.policy = icom::Policy::block;
  auto sub = domain.subscriber<icom::Frame>(options);

  const auto [participant, writer] = dds_test::foreign_envelope_endpoint(system, "icom/camera/bad", true);
  ASSERT_GT(participant, 0);
  ASSERT_GT(writer, 0) << "no plain writer, or it did not match";

  namespace d = icom::internal::dds;
  const std::uint64_t frame_type =
      d::type_id("icom::Frame", 0, 0, true, static_cast<int>(icom::Pattern::pub_sub));
  std::vector<std::uint8_t> payload(256, 7);
  // A hand-built icom_dds::Envelope2, as a peer of another version or a hostile one writes it.
  struct Bad {
    icom_dds_Envelope2 sample;
    const char* reason;  // what the log line must say
  };
  auto envelope = [&](std::uint64_t type, std::uint64_t payload_size, std::uint32_t width,
                      std::uint32_t height, std::uint32_t stride, std::uint32_t format, std::uint64_t tag,
                      const char* reason) {
    d::Envelope fields;
    fields.type_id = type;
    fields.seq = tag;
    fields.header.user_tag = tag;
    fields.flags = d::kFlagFrame;
    fields.header.payload_size = payload_size;
    fields.header.width = width;
    fields.header.height = height;
    fields.header.stride = stride;
    fields.header.pixel_format = static_cast<icom::PixelFormat>(format);
    Bad bad{};
    d::encode_fixed(fields, bad.sample.fields);
    bad.sample.data._buffer = payload.data();
    bad.sample.data._length = static_cast<std::uint32_t>(payload.size());
    bad.sample.data._maximum = bad.sample.data._length;
    bad.reason = reason;
    return bad;
  };
  const auto gray = static_cast<std::uint32_t>(icom::PixelFormat::gray8);
  std::vector<Bad> bad = {
      envelope(frame_type ^ 1, 256, 16, 16, 16, gray, 1, "another message type"),
      envelope(frame_type, 4096, 16, 16, 16, gray, 2, "size mismatch"),  // payload_size vs payload length
      envelope(frame_type, 256, 1u << 30, 1u << 30, 0, gray, 3, "absurd"),
      envelope(frame_type, 256, 64, 64, 64, gray, 4, "absurd"),  // 64x64 in 256 bytes
      envelope(frame_type, 256, 16, 16, 8, gray, 5, "absurd"),   // stride below the row
      envelope(frame_type, 256, 16, 16, 16, 999, 6, "absurd"),   // unknown pixel format
      envelope(frame_type, 256, 16, 16, 16, gray, 7, "unknown envelope version"),
      envelope(frame_type, 256, 16, 16, 16, gray, 8, "unknown envelope version"),
      envelope(frame_type, 256, 16, 16, 16, gray, 9, "another message type"),
  };
  bad[6].sample.fields[0] = d::kEnvelopeVersion + 1;  // a later icom's layout
  bad[7].sample.fields[2] = 1;                        // reserved bytes set
  bad[8].sample.fields[1] = d::kFlagFrame | 4;        // an unknown flag
  for (auto& e : bad) ASSERT_EQ(dds_write(writer, &e.sample), 0);
  auto good = envelope(frame_type, 256, 16, 16, 16, gray, 77, "");
  ASSERT_EQ(dds_write(writer, &good.sample), 0);
  auto sample = sub.receive(5s);
  ASSERT_TRUE(sample) << sample.error().message();
  EXPECT_EQ(sample->header().user_tag, 77u);
  EXPECT_EQ(sample->payload().size(), 256u);
  EXPECT_EQ(sub.statistics().dropped, bad.size());
  // Every refusal is logged with the topic, the writer's GUID and the reason.
  dds_guid_t guid{};
  ASSERT_EQ(dds_get_guid(writer, &guid), 0);
  char first_word[16];
  std::snprintf(first_word, sizeof first_word, "%02x%02x%02x%02x:", guid.v[0], guid.v[1], guid.v[2],
                guid.v[3]);
  {
    std::lock_guard lock(mutex);
    ASSERT_EQ(logged.size(), bad.size());
    for (std::size_t i = 0; i < bad.size(); ++i) {
      EXPECT_NE(logged[i].find(bad[i].reason), std::string::npos) << i << ": " << logged[i];
      EXPECT_NE(logged[i].find("'camera/bad'"), std::string::npos) << logged[i];
      EXPECT_NE(logged[i].find(std::string("from writer ") + first_word), std::string::npos) << logged[i];
    }
  }
  dds_delete(participant);
}

// A peer with the layout before Envelope2 (icom_dds::Envelope, 16 members; tests/dds/
// icom_dds_v1.idl is a copy of it) on the same topic: Cyclone matches by topic and type name,
// so neither end ever matches the other, no sample of it reaches icom (nothing to misread),
// and icom's own writer is not held up by it.
TEST(DdsBadInput, OldEnvelopePeerDoesNotMatch) {
  const auto system = unique("old_peer");
  icom::Domain domain(system, icom::Transport::dds, dds_test::settings());
  auto options = topic("camera/old");
  options.max_payload = 1024;
  options.depth = 4;
  auto sub = domain.subscriber<icom::Frame>(options);
  auto pub = domain.publisher<icom::Frame>(options);

  const auto [participant, qos] = foreign_peer(system);
  ASSERT_GT(participant, 0);
  const dds_entity_t old_topic =
      dds_create_topic(participant, &icom_dds_Envelope_desc, "icom/camera/old", nullptr, nullptr);
  ASSERT_GT(old_topic, 0);
  const dds_entity_t old_writer = dds_create_writer(participant, old_topic, qos, nullptr);
  ASSERT_GT(old_writer, 0);

  // icom's own writer and reader match each other (the control that discovery ran) ...
  icom::FrameHeader header{};
  header.user_tag = 1;
  ASSERT_TRUE(eventually([&] {
    (void)pub.publish(header, {});
    return sub.receive(10ms).ok();
  }));
  std::this_thread::sleep_for(300ms);
  // ... and never the old writer.
  dds_publication_matched_status_t published{};
  ASSERT_EQ(dds_get_publication_matched_status(old_writer, &published), 0);
  EXPECT_EQ(published.total_count, 0u);
  icom_dds_Envelope old{};
  old.type_id =
      icom::internal::dds::type_id("icom::Frame", 0, 0, true, static_cast<int>(icom::Pattern::pub_sub));
  old.flags = 1;
  ASSERT_EQ(dds_write(old_writer, &old), 0);
  header.user_tag = 2;
  ASSERT_TRUE(pub.publish(header, {}));
  auto sample = sub.receive(2s);
  while (sample && sample->header().user_tag == 1) sample = sub.receive(2s);  // left from the warm-up
  ASSERT_TRUE(sample) << sample.error().message();
  EXPECT_EQ(sample->header().user_tag, 2u);
  EXPECT_FALSE(sub.receive(200ms).ok());
  EXPECT_EQ(sub.statistics().dropped, 0u);  // nothing arrived to refuse
  dds_delete(old_writer);

  // An old reader: never matched by icom's writer, gets none of its samples.
  const dds_entity_t old_reader = dds_create_reader(participant, old_topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(old_reader, 0);
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(pub.publish(header, {}));
    std::this_thread::sleep_for(30ms);
  }
  dds_subscription_matched_status_t subscribed{};
  ASSERT_EQ(dds_get_subscription_matched_status(old_reader, &subscribed), 0);
  EXPECT_EQ(subscribed.total_count, 0u);
  icom_dds_Envelope received{};
  void* buffers[1] = {&received};
  dds_sample_info_t info{};
  EXPECT_EQ(dds_take(old_reader, buffers, &info, 1, 1), 0);
  icom_dds_Envelope_free(&received, DDS_FREE_CONTENTS);
  dds_delete(participant);
}

}  // namespace
