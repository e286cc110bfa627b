// `ros2 = true` for generated types (dds/ros2_typed_format.cpp): typed endpoints of the
// shipped ROS 2 messages (icom::messages) icom <-> icom over real DDS (two Domains, so two
// Cyclone participants, of one process), the bytes on the wire (read by a plain Cyclone
// reader), the refusals, and malformed samples from a raw writer.

#include <gtest/gtest.h>

#include <geometry_msgs/msg/Point.hpp>
#include <geometry_msgs/msg/PoseStamped.hpp>
#include <mutex>
#include <sensor_msgs/msg/PointCloud2.hpp>
#include <std_msgs/msg/String.hpp>
#include <string>
#include <vector>

#include "../idl/handwritten_sample.hpp"
#include "dds/cdr_serdata.hpp"
#include "dds/transport.hpp"
#include "dds_test_support.hpp"
#include "icom/error.hpp"
#include "icom/internal/type_ops.hpp"

namespace {

using namespace std::chrono_literals;
using dds_test::eventually;
using dds_test::unique;
namespace d = icom::internal::dds;

icom::TopicOptions ros2_topic(const std::string& name) {
  auto options = dds_test::topic(name);
  options.ros2 = true;
  options.policy = icom::Policy::block;  // KEEP_ALL, reliable: every sample, in order
  options.depth = 16;
  options.block_timeout = 5s;
  return options;
}

// A Domain on this test's DDS domain id; `log` gets its DDS log lines when given.
icom::Domain domain(const std::string& system, std::function<void(std::string_view)> log = {}) {
  auto settings = dds_test::settings();
  settings.log = std::move(log);
  return icom::Domain(system, icom::Transport::dds, settings);
}

// icom's CDR body of `value` (idl/cdr.hpp).
template <class T>
std::vector<std::byte> body_of(const T& value) {
  std::vector<std::byte> body(icom::idl::cdr_size(value));
  std::size_t written = 0;
  EXPECT_TRUE(icom::idl::cdr_write(value, body, written));
  body.resize(written);
  return body;
}

// Publishes `first` until the subscriber got one (discovery done both ways), then drains it.
template <class T>
void match(icom::Publisher<T>& pub, icom::Subscriber<T>& sub, const T& first) {
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(pub.publish(first));
    return sub.receive(20ms).ok();
  }));
  while (sub.receive(100ms)) {
  }
}

struct RawPeer {
  dds_entity_t participant = 0;
  dds_entity_t endpoint = 0;
  const ddsi_sertype* sertype = nullptr;
  d::Recycler* recycler = d::Recycler::create();
  RawPeer(const std::string& topic, const char* type_name, bool writer) {
    participant =
        dds_create_participant(static_cast<dds_domainid_t>(dds_test::domain_id()), nullptr, nullptr);
    ddsi_sertype* type = d::make_cdr_sertype(type_name, recycler);
    const dds_entity_t t =
        dds_create_topic_sertype(participant, topic.c_str(), &type, nullptr, nullptr, nullptr);
    if (t < 0) {
      ADD_FAILURE() << "no topic " << topic << ": " << dds_strretcode(t);
      ddsi_sertype_unref(type);
      return;
    }
    sertype = type;
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
    endpoint = writer ? dds_create_writer(participant, t, qos, nullptr)
                      : dds_create_reader(participant, t, qos, nullptr);
    dds_delete_qos(qos);
  }
  ~RawPeer() {
    if (participant > 0) dds_delete(participant);
    recycler->drop();
  }
  bool matched(std::uint32_t count = 1) const {
    return eventually([&] {
      std::uint32_t now = 0;
      dds_publication_matched_status_t pub{};
      dds_subscription_matched_status_t sub{};
      if (dds_get_publication_matched_status(endpoint, &pub) == 0)
        now = pub.current_count;
      else if (dds_get_subscription_matched_status(endpoint, &sub) == 0)
        now = sub.current_count;
      return now >= count;
    });
  }
  bool write(const std::vector<std::uint8_t>& sample) const {
    std::byte* out = nullptr;
    ddsi_serdata* data = d::make_cdr_serdata(sertype, sample.size(), out);
    if (data == nullptr) return false;
    std::memcpy(out, sample.data(), sample.size());
    return dds_writecdr(endpoint, data) == 0;
  }
  // The next sample's bytes as received (encapsulation header included), or empty.
  std::vector<std::uint8_t> take(std::chrono::milliseconds timeout = 5s) const {
    std::vector<std::uint8_t> bytes;
    eventually(
        [&] {
          ddsi_serdata* data = nullptr;
          dds_sample_info_t info{};
          if (dds_takecdr(endpoint, &data, 1, &info, DDS_ANY_STATE) != 1) return false;
          bytes.resize(ddsi_serdata_size(data));
          ddsi_serdata_to_ser(data, 0, bytes.size(), bytes.data());
          ddsi_serdata_unref(data);
          return true;
        },
        timeout);
    return bytes;
  }
};

// A unique topic name of DDS's plain characters, so that `rt/<name>` is the DDS topic as it is.
std::string plain_unique(const std::string& stem) {
  std::string name = unique(stem);
  for (char& c : name)
    if (c == '-') c = '_';
  return name;
}

std::vector<std::uint8_t> wire(std::initializer_list<std::uint8_t> header,
                               const std::vector<std::byte>& body) {
  std::vector<std::uint8_t> bytes(header);
  for (const auto b : body) bytes.push_back(std::to_integer<std::uint8_t>(b));
  return bytes;
}

geometry_msgs::msg::PoseStamped a_pose() {
  geometry_msgs::msg::PoseStamped pose;
  pose.header.stamp.sec = -7;
  pose.header.stamp.nanosec = 999999999;
  pose.header.frame_id = "map";
  pose.pose.position.x = 1.5;
  pose.pose.position.y = -2.25;
  pose.pose.position.z = 3e10;
  pose.pose.orientation.z = 0.7071067811865476;
  pose.pose.orientation.w = 0.7071067811865476;
  return pose;
}

TEST(DdsRos2Typed, StringAndPoseStampedGoIcomToIcomOnRtTopics) {
  const auto system = unique("ros2typed");
  auto a = domain(system);
  auto b = domain(system + "-other");  // another icom system: ROS topics have no partition
  {
    const auto options = ros2_topic(unique("chatter"));
    auto sub = b.subscriber<std_msgs::msg::String>(options);
    auto pub = a.publisher<std_msgs::msg::String>(options);
    match(pub, sub, std_msgs::msg::String{"hello"});
    for (const std::string& text :
         std::vector<std::string>{"", "x", "hello, ROS 2", std::string(1000, 'q')}) {
      ASSERT_TRUE(pub.publish(std_msgs::msg::String{text}));
      auto sample = sub.receive(5s);
      ASSERT_TRUE(sample) << "'" << text << "': " << sample.error().message();
      EXPECT_EQ((*sample)->data, text);
      const auto body = body_of(std_msgs::msg::String{text});
      ASSERT_GE(sample->serialized().size(), body.size());
      EXPECT_TRUE(std::equal(body.begin(), body.end(), sample->serialized().begin()));
    }
    EXPECT_EQ(sub.statistics().dropped, 0u);
  }
  {
    const auto options = ros2_topic(unique("pose"));
    auto sub = b.subscriber<geometry_msgs::msg::PoseStamped>(options);
    auto pub = a.publisher<geometry_msgs::msg::PoseStamped>(options);
    auto pose = a_pose();
    match(pub, sub, pose);
    for (const std::string frame : {"", "base_link", "odom/with/a/longer/name"}) {
      pose.header.frame_id = frame;
      pose.pose.position.x += 1;
      ASSERT_TRUE(pub.publish(pose));
      auto sample = sub.receive(5s);
      ASSERT_TRUE(sample) << sample.error().message();
      EXPECT_EQ(**sample, pose);
    }
  }
}

TEST(DdsRos2Typed, TheWireIsHeaderBodyAndZeroPaddingUnderTheRosNames) {
  auto a = domain(unique("ros2wire"));
  {
    const std::string name = plain_unique("wire/chatter");
    auto pub = a.publisher<std_msgs::msg::String>(ros2_topic(name));
    RawPeer raw("rt/" + name, "std_msgs::msg::dds_::String_", false);
    ASSERT_GT(raw.endpoint, 0);
    ASSERT_TRUE(raw.matched());
    ASSERT_TRUE(pub.wait_for_readers(1, 10s));
    ASSERT_TRUE(pub.publish(std_msgs::msg::String{"hi"}));  // body 03 00 00 00 'h' 'i' 00
    EXPECT_EQ(raw.take(), (std::vector<std::uint8_t>{0, 1, 0, 0, 3, 0, 0, 0, 'h', 'i', 0, 0}));
    // A loaned message, serialised into its slot by the loan, goes out the same way.
    const std::string large(300000, 'L');
    ASSERT_TRUE(pub.publish(std_msgs::msg::String{large}));
    auto expected = wire({0, 1, 0, 0}, body_of(std_msgs::msg::String{large}));
    expected.resize((expected.size() + 3) / 4 * 4, 0);  // zero padding to 4
    EXPECT_EQ(raw.take(), expected);
  }
  {
    // A fixed type's slot holds the object; the wire holds its CDR.
    const std::string name = plain_unique("wire/point");
    auto pub = a.publisher<geometry_msgs::msg::Point>(ros2_topic(name));
    RawPeer raw("rt/" + name, "geometry_msgs::msg::dds_::Point_", false);
    ASSERT_TRUE(raw.matched());
    ASSERT_TRUE(pub.wait_for_readers(1, 10s));
    geometry_msgs::msg::Point point;
    point.x = 1.0;
    point.y = -2.0;
    point.z = 0.5;
    ASSERT_TRUE(pub.publish(point));
    EXPECT_EQ(raw.take(), wire({0, 1, 0, 0}, body_of(point)));
  }
}

TEST(DdsRos2Typed, AFixedTypeArrivesAsTheObject) {
  const auto system = unique("ros2fixed");
  auto a = domain(system);
  auto b = domain(system);
  const auto options = ros2_topic(unique("point"));
  auto sub = b.subscriber<geometry_msgs::msg::Point>(options);
  auto pub = a.publisher<geometry_msgs::msg::Point>(options);
  match(pub, sub, geometry_msgs::msg::Point{});
  geometry_msgs::msg::Point point;
  point.x = -1.25;
  point.y = 1e-300;
  point.z = 42.0;
  ASSERT_TRUE(pub.publish(point));
  auto sample = sub.receive(5s);
  ASSERT_TRUE(sample) << sample.error().message();
  EXPECT_EQ(**sample, point);
}

TEST(DdsRos2Typed, LargeMessagesGoOutFromTheirSlotsIntact) {
  const auto system = unique("ros2large");
  auto a = domain(system);
  auto b = domain(system);
  auto options = ros2_topic(unique("large"));
  options.max_payload = 1u << 20;
  auto sub = b.subscriber<std_msgs::msg::String>(options);
  auto pub = a.publisher<std_msgs::msg::String>(options);
  match(pub, sub, std_msgs::msg::String{"m"});
  for (const std::size_t size : {300000u, 300001u, 300002u, 700003u}) {  // every padding
    std::string text(size, 'a');
    for (std::size_t i = 0; i < size; ++i) text[i] = static_cast<char>('a' + i % 26);
    ASSERT_TRUE(pub.publish(std_msgs::msg::String{text}));
    auto sample = sub.receive(5s);
    ASSERT_TRUE(sample) << size << ": " << sample.error().message();
    EXPECT_EQ((*sample)->data, text) << size;
  }
  EXPECT_EQ(sub.statistics().dropped, 0u);
}

// The message of the icom::Error that `make` throws, or "(no error)".
template <class Make>
std::string error_of(Make&& make) {
  try {
    make();
  } catch (const icom::Error& error) {
    return error.what();
  }
  return "(no error)";
}

TEST(DdsRos2Typed, PushPullReqRepAndTypesWithoutARosNameAreRefused) {
  auto a = domain(unique("ros2refuse"));
  const auto push = error_of([&] { a.pusher<std_msgs::msg::String>(ros2_topic("jobs")); });
  EXPECT_NE(push.find("ROS 2 has no PUSH-PULL"), std::string::npos) << push;
  const auto unnamed = error_of([&] { a.publisher<t::Sample>(ros2_topic("plain")); });
  EXPECT_NE(unnamed.find("topic 'plain'"), std::string::npos) << unnamed;
  EXPECT_NE(unnamed.find("'t::Sample' has none"), std::string::npos) << unnamed;
  // The format itself refuses what the options' check lets through to it.
  auto participant = icom::internal::DdsParticipant::create(unique("ros2refuse"), dds_test::settings());
  icom::internal::TopicSpec spec;
  spec.identity = "std_msgs::msg::String";
  spec.message_size[0] = 4096;
  spec.ops[0] = spec.ops[1] = &icom::internal::type_ops<std_msgs::msg::String>();
  auto open = [&](icom::Pattern pattern, icom::internal::Role role) {
    auto options = ros2_topic("rpc");
    options.pattern = pattern;
    return error_of([&] { icom::internal::DdsTransport::open(participant, options, pattern, role, spec); });
  };
  const auto pull = open(icom::Pattern::push_pull, icom::internal::Role::puller);
  EXPECT_NE(pull.find("ROS 2 has no PUSH-PULL"), std::string::npos) << pull;
  const auto rpc = open(icom::Pattern::req_rep, icom::internal::Role::replier);
  EXPECT_NE(rpc.find("topic 'rpc'"), std::string::npos) << rpc;
  EXPECT_NE(rpc.find("REQ-REP (ROS 2 services) is not supported yet"), std::string::npos) << rpc;
}

// A hostile or broken peer's samples on the topic: refused (counted in `dropped`, logged with
// the reason and where in the body), and the good samples after them still arrive.
TEST(DdsRos2Typed, MalformedSamplesAreDroppedCountedAndLogged) {
  std::mutex mutex;
  std::vector<std::string> logged;
  auto a = domain(unique("ros2bad"), [&](std::string_view line) {
    std::lock_guard lock(mutex);
    logged.emplace_back(line);
  });
  struct Bad {
    std::vector<std::uint8_t> sample;
    const char* reason;  // in the log line
  };
  const std::string chatter = plain_unique("bad/chatter");
  const std::string cloud = plain_unique("bad/cloud");
  auto strings = a.subscriber<std_msgs::msg::String>(ros2_topic(chatter));
  auto clouds = a.subscriber<sensor_msgs::msg::PointCloud2>(ros2_topic(cloud));
  RawPeer raw_strings("rt/" + chatter, "std_msgs::msg::dds_::String_", true);
  RawPeer raw_clouds("rt/" + cloud, "sensor_msgs::msg::dds_::PointCloud2_", true);
  ASSERT_TRUE(raw_strings.matched());
  ASSERT_TRUE(raw_clouds.matched());
  std::this_thread::sleep_for(100ms);  // the icom side matched too
  const std::vector<Bad> bad_strings = {
      {{0, 1, 0, 0, 100, 0, 0, 0, 'a', 'b', 'c'}, "truncated sample"},       // length beyond the bytes
      {{0, 1, 0, 0, 3, 0, 0, 0, 'a', 'b', 'c'}, "bad string"},               // no NUL
      {{0, 1, 0, 0, 0, 0, 0, 0}, "bad string"},                              // length 0
      {{0, 1, 0, 0, 2, 0}, "truncated sample"},                              // not even the length
      {{0, 0, 0, 0, 0, 0, 0, 3, 'a', 'b', 0}, "unknown CDR encapsulation"},  // big-endian
      {{0, 7, 0, 0, 3, 0, 0, 0, 'a', 'b', 0}, "unknown CDR encapsulation"},  // XCDR2
  };
  // PointCloud2: header (stamp 8, frame_id "" 5), pad to 16, height, width, then `fields`.
  const std::vector<std::uint8_t> cloud_start = {0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 1, 0,
                                                 0, 0, 0, 0, 0, 0, 4, 0, 0, 0, 8, 0, 0, 0};
  auto with = [&](std::initializer_list<std::uint8_t> tail) {
    auto bytes = cloud_start;
    bytes.insert(bytes.end(), tail);
    return bytes;
  };
  const std::vector<Bad> bad_clouds = {
      {with({0xf0, 0xff, 0xff, 0xff}), "truncated sample"},          // a huge count of fields
      {with({2, 0, 0, 0, 2, 0, 0, 0, 'x', 0}), "truncated sample"},  // 2 fields in 6 bytes
      {with({0, 0, 0, 0, 2}), "does not decode"},                    // is_bigendian = 2
  };
  const std::vector<std::string> cloud_paths = {"'fields'", "'fields", "'is_bigendian'"};
  for (const auto& bad : bad_strings) ASSERT_TRUE(raw_strings.write(bad.sample));
  // A good one after them, with options and trailing bytes a peer may send.
  ASSERT_TRUE(raw_strings.write({0, 1, 0, 3, 3, 0, 0, 0, 'o', 'k', 0, 0xee}));
  auto text = strings.receive(5s);
  ASSERT_TRUE(text) << text.error().message();
  EXPECT_EQ((*text)->data, "ok");
  EXPECT_EQ(strings.statistics().dropped, bad_strings.size());

  for (const auto& bad : bad_clouds) ASSERT_TRUE(raw_clouds.write(bad.sample));
  sensor_msgs::msg::PointCloud2 good;
  good.header.frame_id = "cam";
  good.height = 1;
  good.width = 2;
  good.fields.resize(1);
  good.fields[0].name = "x";
  good.data = {1, 2, 3};
  ASSERT_TRUE(raw_clouds.write(wire({0, 1, 0, 0}, body_of(good))));
  auto shape = clouds.receive(5s);
  ASSERT_TRUE(shape) << shape.error().message();
  EXPECT_EQ(**shape, good);
  EXPECT_EQ(clouds.statistics().dropped, bad_clouds.size());

  std::lock_guard lock(mutex);
  ASSERT_EQ(logged.size(), bad_strings.size() + bad_clouds.size());
  for (std::size_t i = 0; i < bad_strings.size(); ++i) {
    EXPECT_NE(logged[i].find("rt/" + chatter), std::string::npos) << logged[i];
    EXPECT_NE(logged[i].find(bad_strings[i].reason), std::string::npos) << i << ": " << logged[i];
  }
  // The codec's status reaches the log: the type, what, and the member's path.
  EXPECT_NE(logged[1].find("(std_msgs::msg::dds_::String_: "), std::string::npos) << logged[1];
  EXPECT_NE(logged[1].find("'data'"), std::string::npos) << logged[1];
  for (std::size_t i = 0; i < bad_clouds.size(); ++i) {
    const auto& line = logged[bad_strings.size() + i];
    EXPECT_NE(line.find(bad_clouds[i].reason), std::string::npos) << line;
    EXPECT_NE(line.find(cloud_paths[i]), std::string::npos) << line;
  }
}

}  // namespace
