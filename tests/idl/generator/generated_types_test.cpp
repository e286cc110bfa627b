// Run-time checks of the generated types: every struct registers itself when the program
// loads (ICOM_IDL_REGISTER), by IDL and ROS 2 name; and, once the static codec exists, the
// generated t::Sample serialises to the bytes Cyclone DDS wrote for it (research §3).
#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <example_interfaces/srv/AddTwoInts.hpp>
#include <gen_test/msg/User.hpp>
#include <geometry_msgs/msg/PoseStamped.hpp>
#include <geometry_msgs/msg/TransformStamped.hpp>
#include <geometry_msgs/msg/TwistStamped.hpp>
#include <nav_msgs/msg/Odometry.hpp>
#include <sample.hpp>
#include <sensor_msgs/msg/CameraInfo.hpp>
#include <sensor_msgs/msg/Imu.hpp>
#include <sensor_msgs/msg/PointCloud2.hpp>
#include <std_msgs/msg/String.hpp>
#include <std_srvs/srv/SetBool.hpp>
#include <stereo_msgs/msg/DisparityImage.hpp>
#include "icom/idl/cdr.hpp"

namespace {

TEST(IdlGeneratorTest, EveryShippedTypeIsRegisteredByBothNames) {
  const char* types[] = {
      "builtin_interfaces::msg::Time",
      "std_msgs::msg::Header",
      "std_msgs::msg::String",
      "geometry_msgs::msg::Point",
      "geometry_msgs::msg::Vector3",
      "geometry_msgs::msg::Quaternion",
      "geometry_msgs::msg::Pose",
      "geometry_msgs::msg::PoseStamped",
      "geometry_msgs::msg::Twist",
      "geometry_msgs::msg::TwistStamped",
      "geometry_msgs::msg::Transform",
      "geometry_msgs::msg::TransformStamped",
      "geometry_msgs::msg::PoseWithCovariance",
      "geometry_msgs::msg::TwistWithCovariance",
      "sensor_msgs::msg::Image",
      "sensor_msgs::msg::CameraInfo",
      "sensor_msgs::msg::RegionOfInterest",
      "sensor_msgs::msg::Imu",
      "sensor_msgs::msg::PointField",
      "sensor_msgs::msg::PointCloud2",
      "stereo_msgs::msg::DisparityImage",
      "nav_msgs::msg::Odometry",
      "example_interfaces::srv::AddTwoInts_Request",
      "example_interfaces::srv::AddTwoInts_Response",
      "std_srvs::srv::SetBool_Request",
      "std_srvs::srv::SetBool_Response",
  };
  for (const char* name : types) {
    auto type = icom::idl::find_type(name);
    ASSERT_NE(type, nullptr) << name;
    EXPECT_EQ(type->name, name);
    std::string scoped = name;
    auto cut = scoped.rfind("::");
    std::string ros2 = scoped.substr(0, cut) + "::dds_::" + scoped.substr(cut + 2) + "_";
    EXPECT_EQ(type->ros2_name, ros2);
    EXPECT_EQ(icom::idl::find_type(ros2), type) << ros2;
  }
}

TEST(IdlGeneratorTest, GeneratedTypesDescribeThemselves) {
  auto sample = icom::idl::find_type("t::Sample");
  ASSERT_NE(sample, nullptr);
  ASSERT_EQ(sample->members.size(), 11u);
  EXPECT_EQ(sample->members[8].name, "bs");
  EXPECT_EQ(sample->members[8].string_bound, 8u);
  EXPECT_EQ(sample->members[9].shape, icom::idl::Shape::sequence);
  EXPECT_EQ(sample->members[9].length, 2u);
  EXPECT_FALSE(sample->fixed_size);
  auto inner = icom::idl::find_type("t::Inner");
  ASSERT_NE(inner, nullptr);
  EXPECT_TRUE(inner->fixed_size);
  auto point = icom::idl::find_type("geometry_msgs::msg::Point");
  ASSERT_NE(point, nullptr);
  EXPECT_TRUE(point->fixed_size);
  EXPECT_FALSE(icom::idl::find_type("nav_msgs::msg::Odometry")->fixed_size);
  EXPECT_NE(icom::idl::find_type("gen_test::msg::User"), nullptr);
  EXPECT_NE(icom::idl::find_type("gen_test::deep::er::Fixed"), nullptr);
}

// Research §3: Cyclone DDS 0.10.2's XCDR1 of this value (4-byte header, 89-byte body, 3 bytes
// of padding to 4 counted in the header's options).
const std::array<unsigned, 96> kSampleXcdr1 = {
    0x00, 0x01, 0x00, 0x03, 0xaa, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0xf0, 0x3f, 0x04, 0x00, 0x00, 0x00, 0x61, 0x62, 0x63, 0x00, 0x02, 0x00, 0x00, 0x00,
    0x07, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x01, 0x00, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0xf0, 0xbf, 0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x40, 0x40,
    0x02, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x78, 0x79, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x05, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0x40, 0xbb, 0x00, 0x00, 0x00};

TEST(IdlGeneratorTest, GeneratedSampleSerialisesAsCycloneDoes) {
  t::Sample value;
  value.o = 0xAA;
  value.d = 1.0;
  value.name = "abc";
  value.v = {7, 8};
  value.b = true;
  value.in = {3, -1.0};
  value.arr = {1.0F, 2.0F, 3.0F};
  value.c = t::Color::BLUE;
  value.bs = "xy";
  value.inners = {{5, 2.5}};
  value.last = 0xBB;
  std::vector<std::byte> body(128);
  std::size_t written = 0;
  auto status = icom::idl::cdr_write(value, body, written);
  ASSERT_TRUE(status) << icom::idl::to_string(status.error) << " at " << status.path;
  ASSERT_EQ(written, 89u);
  EXPECT_EQ(icom::idl::cdr_size(value), 89u);
  for (std::size_t i = 0; i < written; i++)
    EXPECT_EQ(static_cast<unsigned>(body[i]), kSampleXcdr1[4 + i]) << "body byte " << i;
  std::vector<std::byte> wire(kSampleXcdr1.size() - 4);
  for (std::size_t i = 0; i < wire.size(); i++) wire[i] = static_cast<std::byte>(kSampleXcdr1[4 + i]);
  t::Sample back;
  ASSERT_TRUE(icom::idl::cdr_read(wire, back));
  EXPECT_EQ(back, value);
}

}  // namespace
