// The other process of the DDS multi-process, namespace and ROS 2 tests. Usage:
//   dds_test_peer MODE domain=N system=S [iface=IF peer=ADDR] [key=value ...]
// MODE: server (replier on `rpc` + frame subscriber on `video`), client (frame publisher +
// requester), push (count=N items on `jobs`, after waiting for pullers=P), pull (prints every
// item it gets),
// ros-pub (frames on `topic` marked ros2, for an independent ROS 2 / Python reader),
// sub (a `dds` subscriber of `topic`, kind=item|frame, policy block: prints "item ID" or
// "frame SEQ SIZE ok|bad", bad when the payload is not bridge_payload(SEQ)), ros-garbage
// (count=N samples on `rt/<topic>` that no sensor_msgs/Image deserialiser accepts, written
// with Cyclone directly once a reader matched: prints "wrote N").
// Lines on stdout say what happened; the tests read them.

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <dds/dds.h>
#include <icom/icom.hpp>

#include "icom_dds.h"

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
volatile std::sig_atomic_t stop = 0;

void say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

icom::TopicOptions dds_topic(const std::string& name) {
  icom::TopicOptions options;
  options.name = name;
  options.transport = icom::Transport::dds;
  return options;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  std::signal(SIGTERM, [](int) { stop = 1; });
  std::signal(SIGINT, [](int) { stop = 1; });
  const std::string mode = argv[1];
  std::map<std::string, std::string> arg;
  for (int i = 2; i < argc; ++i) {
    const std::string text = argv[i];
    const auto eq = text.find('=');
    if (eq != std::string::npos) arg[text.substr(0, eq)] = text.substr(eq + 1);
  }
  auto get = [&](const std::string& key, const std::string& fallback) {
    return arg.count(key) ? arg[key] : fallback;
  };
  icom::DdsSettings settings;
  icom::set_dds_option(settings, "domain_id", get("domain", "0"));
  if (arg.count("iface")) icom::set_dds_option(settings, "interfaces", arg["iface"]);
  if (arg.count("peer")) icom::set_dds_option(settings, "peers", arg["peer"]);
  icom::Domain domain(get("system", "dds-test"), icom::Transport::dds, settings);
  const std::size_t frame_bytes = std::stoul(get("bytes", "200000"));

  if (mode == "server") {
    auto video = dds_topic("video");
    video.max_payload = 16u << 20;
    auto sub = domain.subscriber<icom::Frame>(video);
    auto replier = domain.replier<Query, Sum>(dds_topic("rpc"));
    std::thread frames([&] {
      while (!stop) {
        auto frame = sub.receive(100ms);
        if (frame)
          say("frame " + std::to_string(frame->header().sequence) + " " +
              std::to_string(frame->payload().size()));
      }
    });
    say("ready " + std::to_string(::getpid()));
    while (!stop)
      (void)replier.serve(
          [](const Query& q) {
            return Sum{q.a + q.b, static_cast<std::uint64_t>(::getpid())};
          },
          100ms);
    frames.join();
    return 0;
  }
  if (mode == "client") {
    auto video = dds_topic("video");
    video.max_payload = 16u << 20;
    auto pub = domain.publisher<icom::Frame>(video);
    auto requester = domain.requester<Query, Sum>(dds_topic("rpc"));
    std::vector<std::byte> payload(frame_bytes, std::byte{0x5a});
    say("ready " + std::to_string(::getpid()));
    for (std::uint64_t n = 1; !stop; ++n) {
      icom::FrameHeader header{};
      header.sequence = n;
      (void)pub.publish(header, payload);
      auto reply = requester.request(Query{static_cast<std::int64_t>(n), 1}, 300ms);
      if (reply && (*reply)->value == static_cast<std::int64_t>(n) + 1)
        say("reply ok " + std::to_string((*reply)->who));
      else if (reply)
        say("reply wrong");
      else
        say("reply " + std::string(icom::to_string(reply.error().code())));
      std::this_thread::sleep_for(30ms);
    }
    return 0;
  }
  if (mode == "push") {
    auto jobs = dds_topic("jobs");
    jobs.policy = icom::Policy::block;
    jobs.depth = 16;
    jobs.block_timeout = 10s;
    auto pusher = domain.pusher<Item>(jobs);
    const std::uint64_t count = std::stoull(get("count", "100"));
    // pullers=N: first wait until N pullers are matched (else the first ones get everything).
    if (const auto pullers = std::stoul(get("pullers", "0")); pullers != 0) {
      if (auto matched = pusher.wait_for_readers(pullers, 30s); !matched) {
        say("error waiting for " + std::to_string(pullers) + " pullers (" + std::to_string(pusher.readers()) +
            "): " + matched.error().message());
        return 1;
      }
      say("matched " + std::to_string(pusher.readers()));
    }
    for (std::uint64_t i = 1; i <= count; ++i) {
      auto pushed = pusher.publish(Item{i});
      if (!pushed) {
        say("error " + pushed.error().message());
        return 1;
      }
    }
    say("pushed " + std::to_string(count));
    std::this_thread::sleep_for(std::chrono::milliseconds(std::stoul(get("linger_ms", "2000"))));
    return 0;
  }
  if (mode == "pull") {
    auto jobs = dds_topic("jobs");
    jobs.policy = icom::Policy::block;
    jobs.depth = 16;
    auto puller = domain.puller<Item>(jobs);
    say("ready " + std::to_string(::getpid()));
    while (!stop) {
      auto item = puller.receive(100ms);
      if (item) say("item " + std::to_string((*item)->id));
    }
    return 0;
  }
  if (mode == "sub") {
    auto options = dds_topic(get("topic", "bridge"));
    options.policy = icom::Policy::block;
    options.depth = 16;
    options.max_payload = 4u << 20;
    if (get("kind", "item") == "frame") {
      auto sub = domain.subscriber<icom::Frame>(options);
      say("ready " + std::to_string(::getpid()));
      while (!stop) {
        auto frame = sub.receive(100ms);
        if (!frame) continue;
        const auto seq = frame->header().sequence;
        const auto payload = frame->payload();
        bool ok = true;
        for (std::size_t i = 0; i < payload.size() && ok; ++i)
          ok = payload[i] == static_cast<std::byte>((seq + i) % 251);
        say("frame " + std::to_string(seq) + " " + std::to_string(payload.size()) + (ok ? " ok" : " bad"));
      }
    } else {
      auto sub = domain.subscriber<Item>(options);
      say("ready " + std::to_string(::getpid()));
      while (!stop) {
        auto item = sub.receive(100ms);
        if (item) say("item " + std::to_string((*item)->id));
      }
    }
    return 0;
  }
  if (mode == "ros-pub") {
    auto options = dds_topic(get("topic", "camera/image"));
    options.ros2 = true;
    options.ros2_frame_id = "icom_camera";
    options.max_payload = 1u << 20;
    auto pub = domain.publisher<icom::Frame>(options);
    const std::uint32_t width = 64, height = 48;
    std::vector<std::byte> payload(width * height * 3);
    for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::byte>(i % 251);
    say("ready " + std::to_string(::getpid()));
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::seconds(std::stoi(get("seconds", "30")));
    for (std::uint64_t n = 1; !stop && std::chrono::steady_clock::now() < until; ++n) {
      icom::FrameHeader header{};
      header.width = width;
      header.height = height;
      header.stride = width * 3;
      header.pixel_format = icom::PixelFormat::rgb8;
      header.timestamp_ns = static_cast<std::int64_t>(n) * 1000000000 + 5;
      (void)pub.publish(header, payload);
      std::this_thread::sleep_for(50ms);
    }
    return 0;
  }
  if (mode == "ros-garbage") {
    // icom_dds::Envelope2's layout under the ROS image's type name (types carry no type
    // information: Cyclone matches by name), its first bytes read as the stamp and a frame_id
    // string of 2^31 bytes: the reader's Cyclone refuses to deserialise it.
    dds_topic_descriptor_t descriptor = icom_dds_Envelope2_desc;
    descriptor.m_typename = "sensor_msgs::msg::dds_::Image_";
    const auto domain_id = static_cast<dds_domainid_t>(std::stoul(get("domain", "0")));
    // icom's configuration (loopback, static peers), so that the test's icom reader meets it.
    const std::string config = icom::cyclone_config(settings);
    const dds_entity_t cyclone = config.empty() ? 0 : dds_create_domain(domain_id, config.c_str());
    const dds_entity_t participant = dds_create_participant(domain_id, nullptr, nullptr);
    const std::string name = "rt/" + get("topic", "camera/image");
    const dds_entity_t topic = dds_create_topic(participant, &descriptor, name.c_str(), nullptr, nullptr);
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
    const dds_entity_t writer = dds_create_writer(participant, topic, qos, nullptr);
    dds_delete_qos(qos);
    if (participant < 0 || topic < 0 || writer < 0) {
      say("error creating the writer");
      return 1;
    }
    dds_publication_matched_status_t matched{};
    for (int i = 0; i < 2000 && matched.current_count == 0 && !stop; ++i) {
      dds_get_publication_matched_status(writer, &matched);
      std::this_thread::sleep_for(5ms);
    }
    if (matched.current_count == 0) {
      say("error: no reader matched");
      return 1;
    }
    std::this_thread::sleep_for(200ms);  // the reader has matched us too
    icom_dds_Envelope2 sample{};
    sample.fields[11] = 0x7f;  // frame_id's length (bytes 8..11, little-endian): 0x7f000000
    const auto count = std::stoul(get("count", "4"));
    for (unsigned long i = 0; i < count; ++i) {
      sample.fields[0] = static_cast<std::uint8_t>(i);
      if (dds_write(writer, &sample) != 0) {
        say("error writing");
        return 1;
      }
    }
    dds_wait_for_acks(writer, DDS_SECS(5));
    say("wrote " + std::to_string(count));
    while (!stop) std::this_thread::sleep_for(50ms);
    dds_delete(participant);
    if (cyclone > 0) dds_delete(cyclone);
    return 0;
  }
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
