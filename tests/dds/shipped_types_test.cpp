// Every shipped ROS 2 type (icom::messages) round-trips on every transport: inproc, shm, DDS
// (icom's envelope) and DDS as a ROS 2 topic (`ros2 = true`), empty and filled (strings and
// sequences long, bounded ones full), and the services' requests and replies over REQ-REP.
// The values are made by a visitor over Traits<T>::fields, so a type added to icom/msg is
// covered by adding it to the list below.

#include <gtest/gtest.h>

#include <builtin_interfaces/msg/Time.hpp>
#include <example_interfaces/srv/AddTwoInts.hpp>
#include <geometry_msgs/msg/Point.hpp>
#include <geometry_msgs/msg/Pose.hpp>
#include <geometry_msgs/msg/PoseStamped.hpp>
#include <geometry_msgs/msg/PoseWithCovariance.hpp>
#include <geometry_msgs/msg/Quaternion.hpp>
#include <geometry_msgs/msg/Transform.hpp>
#include <geometry_msgs/msg/TransformStamped.hpp>
#include <geometry_msgs/msg/Twist.hpp>
#include <geometry_msgs/msg/TwistStamped.hpp>
#include <geometry_msgs/msg/TwistWithCovariance.hpp>
#include <geometry_msgs/msg/Vector3.hpp>
#include <nav_msgs/msg/Odometry.hpp>
#include <sensor_msgs/msg/CameraInfo.hpp>
#include <sensor_msgs/msg/Image.hpp>
#include <sensor_msgs/msg/Imu.hpp>
#include <sensor_msgs/msg/PointCloud2.hpp>
#include <sensor_msgs/msg/PointField.hpp>
#include <sensor_msgs/msg/RegionOfInterest.hpp>
#include <std_msgs/msg/Header.hpp>
#include <std_msgs/msg/String.hpp>
#include <std_srvs/srv/SetBool.hpp>
#include <stereo_msgs/msg/DisparityImage.hpp>
#include <thread>

#include "dds_test_support.hpp"

namespace {

using namespace std::chrono_literals;
using dds_test::make_domain;
using dds_test::topic;
using dds_test::unique;

// Fills every member from `seed`: numbers that differ per member, strings of 300 characters
// (a bounded one at its bound), sequences of 40 elements (a bounded one at its bound).
struct Filler {
  std::uint32_t seed;

  template <class M>
  void operator()(const icom::idl::Field& field, M& member) {
    fill(member, field);
  }

  template <class M>
  void fill(M& value, const icom::idl::Field& field) {
    ++seed;
    if constexpr (std::is_same_v<M, bool>) {
      value = seed % 2 == 1;
    } else if constexpr (std::is_enum_v<M>) {
      const auto& values = icom::idl::EnumTraits<M>::values;
      value = static_cast<M>(values[seed % values.size()].value);
    } else if constexpr (std::is_arithmetic_v<M>) {
      value = static_cast<M>(seed % 100 + 1);
    } else if constexpr (std::is_same_v<M, std::string>) {
      value.assign(field.string_bound != 0 ? field.string_bound : 300, static_cast<char>('a' + seed % 26));
    } else if constexpr (icom::idl::cdr::is_std_array<M>::value) {
      for (auto& element : value) fill(element, field);
    } else if constexpr (icom::idl::cdr::is_vector<M>::value) {
      value.resize(field.sequence_bound != 0 ? field.sequence_bound : 40);
      for (std::size_t i = 0; i < value.size(); ++i) {
        typename M::value_type element{};
        fill(element, icom::idl::Field{field.name, 0, field.string_bound});
        value[i] = element;
      }
    } else {
      icom::idl::Traits<M>::fields(*this, value);
    }
  }
};

template <class T>
T filled(std::uint32_t seed) {
  T value{};
  Filler{seed}.fill(value, icom::idl::Field{});
  return value;
}

icom::TopicOptions options_for(const std::string& name, icom::Transport transport, bool ros2) {
  auto options = topic(name);
  options.transport = transport;
  options.policy = icom::Policy::block;
  options.depth = 4;
  options.max_payload = 1u << 20;
  options.ros2 = ros2;
  return options;
}

template <class T>
void round_trip(icom::Transport transport, bool ros2) {
  SCOPED_TRACE(std::string(icom::idl::Traits<T>::name) + " on " + std::string(icom::to_string(transport)) +
               (ros2 ? " (ros2)" : ""));
  const std::string system = unique("shipped");
  auto a = make_domain(system);
  auto b = make_domain(system);
  const std::string name = unique("t");
  auto sub = b.subscriber<T>(options_for(name, transport, ros2));
  auto pub = (transport == icom::Transport::dds ? a : b).template publisher<T>(options_for(name, transport, ros2));
  ASSERT_TRUE(pub.wait_for_readers(1, 10s));
  const std::vector<T> values = {T{}, filled<T>(1), filled<T>(7)};
  for (const auto& value : values) ASSERT_TRUE(pub.publish(value));
  for (const auto& value : values) {
    auto sample = sub.receive(10s);
    ASSERT_TRUE(sample) << sample.error().message();
    EXPECT_TRUE(**sample == value);
  }
  EXPECT_EQ(sub.statistics().dropped, 0u);
}

template <class T>
class ShippedMessage : public ::testing::Test {};
using Messages = ::testing::Types<
    builtin_interfaces::msg::Time, std_msgs::msg::Header, std_msgs::msg::String, geometry_msgs::msg::Point,
    geometry_msgs::msg::Vector3, geometry_msgs::msg::Quaternion, geometry_msgs::msg::Pose,
    geometry_msgs::msg::PoseStamped, geometry_msgs::msg::Twist, geometry_msgs::msg::TwistStamped,
    geometry_msgs::msg::Transform, geometry_msgs::msg::TransformStamped, geometry_msgs::msg::PoseWithCovariance,
    geometry_msgs::msg::TwistWithCovariance, nav_msgs::msg::Odometry, sensor_msgs::msg::Image,
    sensor_msgs::msg::CameraInfo, sensor_msgs::msg::RegionOfInterest, sensor_msgs::msg::Imu,
    sensor_msgs::msg::PointField, sensor_msgs::msg::PointCloud2, stereo_msgs::msg::DisparityImage>;
TYPED_TEST_SUITE(ShippedMessage, Messages);

TYPED_TEST(ShippedMessage, RoundTripsOnEveryTransport) {
  round_trip<TypeParam>(icom::Transport::inproc, false);
  round_trip<TypeParam>(icom::Transport::shm, false);
  round_trip<TypeParam>(icom::Transport::dds, false);
  round_trip<TypeParam>(icom::Transport::dds, true);
}

template <class Req, class Rep>
void call(icom::Transport transport) {
  SCOPED_TRACE(std::string(icom::idl::Traits<Req>::name) + " on " + std::string(icom::to_string(transport)));
  const std::string system = unique("service");
  auto a = make_domain(system);
  auto b = make_domain(system);
  const std::string name = unique("s");
  auto replier = b.replier<Req, Rep>(options_for(name, transport, false));
  auto requester = (transport == icom::Transport::dds ? a : b).template requester<Req, Rep>(
      options_for(name, transport, false));
  std::thread server([&] {
    for (std::uint32_t i = 0; i < 3; ++i) ASSERT_TRUE(replier.serve([](const Req&) { return filled<Rep>(5); }, 20s));
  });
  for (std::uint32_t i = 0; i < 3; ++i) {
    auto reply = requester.request(filled<Req>(i), 20s);
    ASSERT_TRUE(reply) << reply.error().message();
    EXPECT_TRUE(**reply == filled<Rep>(5));
  }
  server.join();
}

TEST(ShippedService, RequestsAndRepliesOnEveryTransport) {
  for (auto transport : {icom::Transport::inproc, icom::Transport::shm, icom::Transport::dds}) {
    call<example_interfaces::srv::AddTwoInts_Request, example_interfaces::srv::AddTwoInts_Response>(transport);
    call<std_srvs::srv::SetBool_Request, std_srvs::srv::SetBool_Response>(transport);
  }
}

}  // namespace
