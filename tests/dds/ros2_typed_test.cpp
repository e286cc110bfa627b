// `ros2 = true` for generated types (dds/ros2_typed_format.cpp): icom <-> icom over real DDS
// (participants of one process, Cyclone's own discovery and delivery), the bytes on the wire
// (read by a plain Cyclone reader), the refusals, and malformed samples from a raw writer.
// The transports are opened directly with a TopicSpec that carries TypeOps, as typed
// endpoints of generated types do; the types are tests/dds/ros2_test_types.hpp.

#include <gtest/gtest.h>

#include <mutex>
#include <string>
#include <vector>

#include "dds/cdr_serdata.hpp"
#include "dds/transport.hpp"
#include "dds_test_support.hpp"
#include "icom/error.hpp"
#include "ros2_test_types.hpp"

namespace {

using namespace std::chrono_literals;
using dds_test::eventually;
using dds_test::unique;
using icom::internal::DdsParticipant;
using icom::internal::DdsTransport;
using icom::internal::Lane;
using icom::internal::Role;
using icom::internal::SlotView;
using icom::internal::TopicSpec;
namespace d = icom::internal::dds;

template <class T>
TopicSpec spec_of(std::size_t max_body = 4096) {
  TopicSpec spec;
  spec.identity = std::string(icom::idl::Traits<T>::name);
  spec.message_size[0] = std::is_trivially_copyable_v<T> ? sizeof(T) : max_body;
  spec.ops[0] = &ros2_test::ops_of<T>();
  return spec;
}

icom::TopicOptions ros2_topic(const std::string& name, icom::Pattern pattern = icom::Pattern::pub_sub) {
  auto options = dds_test::topic(name);
  options.ros2 = true;
  options.pattern = pattern;
  options.policy = icom::Policy::block;  // KEEP_ALL, reliable: every sample, in order
  options.depth = 16;
  options.block_timeout = 5s;
  return options;
}

struct Pair {
  std::shared_ptr<DdsTransport> writer, reader;
};

Pair open_pair(const std::shared_ptr<DdsParticipant>& a, const std::shared_ptr<DdsParticipant>& b,
               const icom::TopicOptions& options, const TopicSpec& spec) {
  Pair pair;
  pair.reader = DdsTransport::open(b, options, icom::Pattern::pub_sub, Role::subscriber, spec);
  pair.writer = DdsTransport::open(a, options, icom::Pattern::pub_sub, Role::writer, spec);
  return pair;
}

// Publishes `bytes` (what a slot of the type holds) from a loaned slot.
void publish(DdsTransport& writer, const std::vector<std::byte>& bytes) {
  auto slot = writer.loan(Lane::primary, bytes.size());
  ASSERT_TRUE(slot) << slot.error().message();
  std::memcpy(slot->data, bytes.data(), bytes.size());
  slot->size = bytes.size();
  const auto published = writer.publish(*slot);
  ASSERT_TRUE(published) << published.error().message();
}

template <class T>
std::vector<std::byte> object_bytes(const T& value) {
  std::vector<std::byte> bytes(sizeof(T));
  std::memcpy(bytes.data(), &value, sizeof(T));
  return bytes;
}

// The next message's bytes, or empty after `timeout`.
std::vector<std::byte> receive(DdsTransport& reader, std::chrono::milliseconds timeout = 5s) {
  auto slot = reader.receive(Lane::primary, 0, icom::internal::Clock::now() + timeout);
  if (!slot) return {};
  std::vector<std::byte> bytes(slot->data, slot->data + slot->size);
  reader.release(*slot);
  return bytes;
}

// Publishes `bytes` until one arrives (discovery done both ways), then drains the reader.
void match(DdsTransport& writer, DdsTransport& reader, const std::vector<std::byte>& bytes) {
  ASSERT_TRUE(eventually([&] {
    publish(writer, bytes);
    return !receive(reader, 20ms).empty();
  }));
  while (!receive(reader, 100ms).empty()) {
  }
}

std::shared_ptr<DdsParticipant> participant(const std::string& system,
                                            icom::DdsSettings settings = dds_test::settings()) {
  return DdsParticipant::create(system, settings);
}

// A plain Cyclone participant with a topic of the CDR sertype: reads or writes the raw
// samples of `rt/<name>` (dds_takecdr / dds_writecdr), as a foreign peer's bytes.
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

TEST(DdsRos2Typed, StringAndPoseStampedGoIcomToIcomOnRtTopics) {
  const auto system = unique("ros2typed");
  auto a = participant(system);
  auto b = participant(system + "-other");  // another icom system: ROS topics have no partition
  {
    const auto options = ros2_topic(unique("chatter"));
    auto [writer, reader] = open_pair(a, b, options, spec_of<std_msgs::msg::String>());
    match(*writer, *reader, ros2_test::body_of(std_msgs::msg::String{"hello"}));
    for (const std::string& text :
         std::vector<std::string>{"", "x", "hello, ROS 2", std::string(1000, 'q')}) {
      publish(*writer, ros2_test::body_of(std_msgs::msg::String{text}));
      const auto got = receive(*reader);
      ASSERT_FALSE(got.empty()) << "'" << text << "' did not arrive";
      std_msgs::msg::String value;
      ASSERT_TRUE(ros2_test::read_body(got, value));
      EXPECT_EQ(value.data, text);
    }
    EXPECT_EQ(reader->statistics().dropped, 0u);
  }
  {
    const auto options = ros2_topic(unique("pose"));
    auto [writer, reader] = open_pair(a, b, options, spec_of<geometry_msgs::msg::PoseStamped>());
    geometry_msgs::msg::PoseStamped pose;
    pose.header.stamp = {-7, 999999999};
    pose.header.frame_id = "map";
    pose.pose.position = {1.5, -2.25, 3e10};
    pose.pose.orientation = {0.0, 0.0, 0.7071067811865476, 0.7071067811865476};
    match(*writer, *reader, ros2_test::body_of(pose));
    for (const std::string frame : {"", "base_link", "odom/with/a/longer/name"}) {
      pose.header.frame_id = frame;
      pose.pose.position.x += 1;
      publish(*writer, ros2_test::body_of(pose));
      const auto got = receive(*reader);
      ASSERT_FALSE(got.empty());
      geometry_msgs::msg::PoseStamped value;
      ASSERT_TRUE(ros2_test::read_body(got, value));
      EXPECT_EQ(value, pose);
    }
  }
}

TEST(DdsRos2Typed, TheWireIsHeaderBodyAndZeroPaddingUnderTheRosNames) {
  const auto system = unique("ros2wire");
  auto a = participant(system);
  const std::string name = plain_unique("wire/chatter");
  const auto options = ros2_topic(name);
  {
    auto writer = DdsTransport::open(a, options, icom::Pattern::pub_sub, Role::writer,
                                     spec_of<std_msgs::msg::String>());
    RawPeer raw("rt/" + name, "std_msgs::msg::dds_::String_", false);
    ASSERT_GT(raw.endpoint, 0);
    ASSERT_TRUE(raw.matched());
    ASSERT_TRUE(eventually([&] { return writer->readers() == 1; }));
    const auto body = ros2_test::body_of(std_msgs::msg::String{"hi"});  // 03 00 00 00 'h' 'i' 00
    publish(*writer, body);
    EXPECT_EQ(raw.take(), (std::vector<std::uint8_t>{0, 1, 0, 0, 3, 0, 0, 0, 'h', 'i', 0, 0}));
  }
  {
    // A fixed type's slot holds the object; the wire holds its CDR.
    const std::string point_name = plain_unique("wire/point");
    auto writer = DdsTransport::open(a, ros2_topic(point_name), icom::Pattern::pub_sub, Role::writer,
                                     spec_of<geometry_msgs::msg::Point>());
    RawPeer raw("rt/" + point_name, "geometry_msgs::msg::dds_::Point_", false);
    ASSERT_TRUE(raw.matched());
    ASSERT_TRUE(eventually([&] { return writer->readers() == 1; }));
    const geometry_msgs::msg::Point point{1.0, -2.0, 0.5};
    publish(*writer, object_bytes(point));
    EXPECT_EQ(raw.take(), wire({0, 1, 0, 0}, ros2_test::body_of(point)));
  }
}

TEST(DdsRos2Typed, AFixedTypeArrivesAsTheObject) {
  const auto system = unique("ros2fixed");
  auto a = participant(system);
  auto b = participant(system);
  const auto options = ros2_topic(unique("point"));
  auto [writer, reader] = open_pair(a, b, options, spec_of<geometry_msgs::msg::Point>());
  match(*writer, *reader, object_bytes(geometry_msgs::msg::Point{}));
  const geometry_msgs::msg::Point point{-1.25, 1e-300, 42.0};
  publish(*writer, object_bytes(point));
  const auto got = receive(*reader);
  ASSERT_EQ(got.size(), sizeof(geometry_msgs::msg::Point));
  geometry_msgs::msg::Point value;
  std::memcpy(&value, got.data(), sizeof value);
  EXPECT_EQ(value, point);
}

TEST(DdsRos2Typed, ALargeMessageGoesOutFromItsSlotIntact) {
  const auto system = unique("ros2large");
  auto a = participant(system);
  auto b = participant(system);
  auto options = ros2_topic(unique("large"));
  options.max_payload = 1u << 20;
  auto [writer, reader] = open_pair(a, b, options, spec_of<std_msgs::msg::String>(1u << 20));
  match(*writer, *reader, ros2_test::body_of(std_msgs::msg::String{"m"}));
  for (const std::size_t size : {300000u, 300001u, 300002u, 700003u}) {  // every padding, from the slot
    std::string text(size, 'a');
    for (std::size_t i = 0; i < size; ++i) text[i] = static_cast<char>('a' + i % 26);
    publish(*writer, ros2_test::body_of(std_msgs::msg::String{text}));
    const auto got = receive(*reader);
    ASSERT_FALSE(got.empty()) << size;
    std_msgs::msg::String value;
    ASSERT_TRUE(ros2_test::read_body(got, value)) << size;
    EXPECT_EQ(value.data, text) << size;
  }
  EXPECT_EQ(reader->statistics().dropped, 0u);
}

TEST(DdsRos2Typed, PushPullReqRepAndTypesWithoutARosNameAreRefused) {
  auto a = participant(unique("ros2refuse"));
  const auto spec = spec_of<std_msgs::msg::String>();
  auto message_of = [&](const icom::TopicOptions& options, icom::Pattern pattern, Role role,
                        const TopicSpec& s) {
    try {
      DdsTransport::open(a, options, pattern, role, s);
    } catch (const icom::Error& error) {
      return std::string(error.what());
    }
    return std::string("(no error)");
  };
  const auto push =
      message_of(ros2_topic("jobs", icom::Pattern::push_pull), icom::Pattern::push_pull, Role::writer, spec);
  EXPECT_NE(push.find("topic 'jobs'"), std::string::npos) << push;
  EXPECT_NE(push.find("ROS 2 has no PUSH-PULL"), std::string::npos) << push;
  const auto rpc =
      message_of(ros2_topic("rpc", icom::Pattern::req_rep), icom::Pattern::req_rep, Role::replier, spec);
  EXPECT_NE(rpc.find("REQ-REP"), std::string::npos) << rpc;
  EXPECT_NE(rpc.find("not supported yet"), std::string::npos) << rpc;
  TopicSpec plain = spec;
  plain.identity = "ros2_test::Plain";
  plain.ops[0] = &ros2_test::ops_of<ros2_test::Plain>();
  const auto unnamed = message_of(ros2_topic("plain"), icom::Pattern::pub_sub, Role::writer, plain);
  EXPECT_NE(unnamed.find("'ros2_test::Plain' has none"), std::string::npos) << unnamed;
  // The options' own check says the same to every transport.
  auto options = ros2_topic("jobs", icom::Pattern::push_pull);
  EXPECT_THROW(options.validate(), icom::Error);
}

// A hostile or broken peer's samples on the topic: refused (counted in `dropped`, logged with
// the reason and where in the body), and the good samples after them still arrive.
TEST(DdsRos2Typed, MalformedSamplesAreDroppedCountedAndLogged) {
  const auto system = unique("ros2bad");
  std::mutex mutex;
  std::vector<std::string> logged;
  auto settings = dds_test::settings();
  settings.log = [&](std::string_view line) {
    std::lock_guard lock(mutex);
    logged.emplace_back(line);
  };
  auto a = participant(system, settings);
  struct Bad {
    std::vector<std::uint8_t> sample;
    const char* reason;  // in the log line
  };
  const std::string chatter = plain_unique("bad/chatter");
  const std::string polygon = plain_unique("bad/polygon");
  auto strings = DdsTransport::open(a, ros2_topic(chatter), icom::Pattern::pub_sub, Role::subscriber,
                                    spec_of<std_msgs::msg::String>());
  auto polygons = DdsTransport::open(a, ros2_topic(polygon), icom::Pattern::pub_sub, Role::subscriber,
                                     spec_of<geometry_msgs::msg::Polygon>());
  RawPeer raw_strings("rt/" + chatter, "std_msgs::msg::dds_::String_", true);
  RawPeer raw_polygons("rt/" + polygon, "geometry_msgs::msg::dds_::Polygon_", true);
  ASSERT_TRUE(raw_strings.matched());
  ASSERT_TRUE(raw_polygons.matched());
  std::this_thread::sleep_for(100ms);  // the icom side matched too
  const std::vector<Bad> bad_strings = {
      {{0, 1, 0, 0, 100, 0, 0, 0, 'a', 'b', 'c'}, "truncated sample"},       // length beyond the bytes
      {{0, 1, 0, 0, 3, 0, 0, 0, 'a', 'b', 'c'}, "bad string"},               // no NUL
      {{0, 1, 0, 0, 0, 0, 0, 0}, "bad string"},                              // length 0
      {{0, 1, 0, 0, 2, 0}, "truncated sample"},                              // not even the length
      {{0, 0, 0, 0, 0, 0, 0, 3, 'a', 'b', 0}, "unknown CDR encapsulation"},  // big-endian
      {{0, 7, 0, 0, 3, 0, 0, 0, 'a', 'b', 0}, "unknown CDR encapsulation"},  // XCDR2
  };
  const std::vector<Bad> bad_polygons = {
      {{0, 1, 0, 0, 0xf0, 0xff, 0xff, 0xff}, "truncated sample"},        // a huge count, no elements
      {{0, 1, 0, 0, 2, 0, 0, 0, 0, 0, 0x80, 0x3f}, "truncated sample"},  // 2 points in 4 bytes
  };
  for (const auto& bad : bad_strings) ASSERT_TRUE(raw_strings.write(bad.sample));
  // A good one after them, with options and trailing bytes a peer may send.
  ASSERT_TRUE(raw_strings.write({0, 1, 0, 3, 3, 0, 0, 0, 'o', 'k', 0, 0xee}));
  const auto got = receive(*strings);
  std_msgs::msg::String text;
  ASSERT_TRUE(ros2_test::read_body(got, text));
  EXPECT_EQ(text.data, "ok");
  EXPECT_EQ(strings->statistics().dropped, bad_strings.size());

  for (const auto& bad : bad_polygons) ASSERT_TRUE(raw_polygons.write(bad.sample));
  ASSERT_TRUE(
      raw_polygons.write(wire({0, 1, 0, 0}, ros2_test::body_of(geometry_msgs::msg::Polygon{{{1, 2, 3}}}))));
  const auto got_polygon = receive(*polygons);
  geometry_msgs::msg::Polygon shape;
  ASSERT_TRUE(ros2_test::read_body(got_polygon, shape));
  EXPECT_EQ(shape, (geometry_msgs::msg::Polygon{{{1, 2, 3}}}));
  EXPECT_EQ(polygons->statistics().dropped, bad_polygons.size());

  std::lock_guard lock(mutex);
  ASSERT_EQ(logged.size(), bad_strings.size() + bad_polygons.size());
  for (std::size_t i = 0; i < bad_strings.size(); ++i) {
    EXPECT_NE(logged[i].find("rt/" + chatter), std::string::npos) << logged[i];
    EXPECT_NE(logged[i].find(bad_strings[i].reason), std::string::npos) << i << ": " << logged[i];
  }
  // The codec's status reaches the log: the type, what, and the member's path.
  EXPECT_NE(logged[1].find("std_msgs::msg::dds_::String_: bad string (length 0 or no NUL) in 'data'"),
            std::string::npos)
      << logged[1];
  for (std::size_t i = 0; i < bad_polygons.size(); ++i) {
    const auto& line = logged[bad_strings.size() + i];
    EXPECT_NE(line.find(bad_polygons[i].reason), std::string::npos) << line;
    EXPECT_NE(line.find("in 'points'"), std::string::npos) << line;
  }
}

}  // namespace
