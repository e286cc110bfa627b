// The transfer's ROS 2 messages (ros_messages.hpp), built from small hand-made results.

#include <bit>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "disparity_image.hpp"
#include "ros_messages.hpp"

namespace {

using namespace stereo::pipeline;

TEST(RosMessages, TheCameraOfTheDefaultReprojection) {
  const auto c = RectifiedCamera::from_q(default_reprojection({160, 120}, 500.0, 0.25));
  EXPECT_DOUBLE_EQ(c.f, 500.0);
  EXPECT_DOUBLE_EQ(c.cx, 79.5);
  EXPECT_DOUBLE_EQ(c.cy, 59.5);
  EXPECT_DOUBLE_EQ(c.baseline, 0.25);
  sensor_msgs::msg::CameraInfo info;
  fill_camera_info(info, ros_header(1'500'000'007, "cam"), 160, 120, c);
  EXPECT_EQ(info.header.stamp.sec, 1);
  EXPECT_EQ(info.header.stamp.nanosec, 500'000'007u);
  EXPECT_EQ(info.distortion_model, "plumb_bob");
  EXPECT_EQ(info.d, std::vector<double>(5, 0.0));
  EXPECT_EQ(info.k, (std::array<double, 9>{500, 0, 79.5, 0, 500, 59.5, 0, 0, 1}));
  EXPECT_EQ(info.r, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  EXPECT_EQ(info.p, (std::array<double, 12>{500, 0, 79.5, 0, 0, 500, 59.5, 0, 0, 0, 1, 0}));
}

TEST(RosMessages, DisparityImageMarksInvalidPixelsAsMinMinusOne) {
  // 4 x 3, valid pixels at (1, 1) = 2.5 px and (2, 2) = 7 px.
  std::vector<std::uint16_t> kitti(12, 0);
  kitti[1 * 4 + 1] = 640;
  kitti[2 * 4 + 2] = 7 * 256;
  stereo_msgs::msg::DisparityImage out;
  fill_disparity_image(out, ros_header(0, "cam"), kitti.data(), 4, 3, 2, 16, 1.0f / 256, {400, 1, 1, 0.1});
  EXPECT_EQ(out.image.encoding, "32FC1");
  EXPECT_EQ(out.image.step, 16u);
  ASSERT_EQ(out.image.data.size(), 48u);
  std::vector<float> d(12);
  std::memcpy(d.data(), out.image.data.data(), 48);
  EXPECT_EQ(d[0], 1.0f) << "invalid = min_disparity - 1";
  EXPECT_EQ(d[5], 2.5f);
  EXPECT_EQ(d[10], 7.0f);
  EXPECT_EQ(out.min_disparity, 2.0f);
  EXPECT_EQ(out.max_disparity, 17.0f);
  EXPECT_EQ(out.delta_d, 1.0f / 256);
  EXPECT_EQ(out.f, 400.0f);
  EXPECT_EQ(out.t, 0.1f);
  EXPECT_EQ(out.valid_window.x_offset, 1u);
  EXPECT_EQ(out.valid_window.y_offset, 1u);
  EXPECT_EQ(out.valid_window.width, 2u);
  EXPECT_EQ(out.valid_window.height, 2u);
  std::fill(kitti.begin(), kitti.end(), 0);  // nothing valid: an empty window
  fill_disparity_image(out, ros_header(0, "cam"), kitti.data(), 4, 3, 0, 16, 1, {400, 1, 1, 0.1});
  EXPECT_EQ(out.valid_window.width, 0u);
  EXPECT_EQ(out.valid_window.height, 0u);
}

TEST(RosMessages, PointCloudHoldsTheValidPointsWithPackedGray) {
  const Eigen::Matrix4d q = default_reprojection({4, 2}, 100.0, 0.5);  // z = 50 / d
  std::vector<std::uint16_t> kitti = {0, 10 * 256, 0, 0, 0, 0, 1 * 256, 0};
  const std::vector<std::uint8_t> gray = {0, 0x7f, 0, 0, 0, 0, 0x20, 0};
  sensor_msgs::msg::PointCloud2 cloud;
  EXPECT_EQ(fill_point_cloud(cloud, ros_header(0, "cam"), kitti.data(), gray.data(), 4, 2, q, 0), 2u);
  ASSERT_EQ(cloud.fields.size(), 4u);
  for (std::uint32_t i = 0; i < 4; ++i) {
    EXPECT_EQ(cloud.fields[i].name, (std::array<const char*, 4>{"x", "y", "z", "rgb"}[i]));
    EXPECT_EQ(cloud.fields[i].offset, 4 * i);
    EXPECT_EQ(cloud.fields[i].datatype, sensor_msgs::msg::PointField::FLOAT32);
    EXPECT_EQ(cloud.fields[i].count, 1u);
  }
  EXPECT_EQ(cloud.point_step, 16u);
  EXPECT_EQ(cloud.height, 1u);
  EXPECT_EQ(cloud.width, 2u);
  EXPECT_EQ(cloud.row_step, 32u);
  EXPECT_TRUE(cloud.is_dense);
  ASSERT_EQ(cloud.data.size(), 32u);
  float p[8];
  std::memcpy(p, cloud.data.data(), 32);
  EXPECT_FLOAT_EQ(p[2], 5.0f);
  EXPECT_FLOAT_EQ(p[0], (1 - 1.5f) * 5.0f / 100);
  EXPECT_EQ(std::bit_cast<std::uint32_t>(p[3]), 0x7f7f7fu);
  EXPECT_FLOAT_EQ(p[6], 50.0f);
  EXPECT_EQ(std::bit_cast<std::uint32_t>(p[7]), 0x202020u);
  // max_depth leaves the far point out; the message kept from the last frame shrinks.
  EXPECT_EQ(fill_point_cloud(cloud, ros_header(0, "cam"), kitti.data(), gray.data(), 4, 2, q, 10), 1u);
  EXPECT_EQ(cloud.width, 1u);
  EXPECT_EQ(cloud.row_step, 16u);
  EXPECT_EQ(cloud.data.size(), 16u);
  EXPECT_EQ(cloud.fields.size(), 4u);
}

TEST(RosMessages, ImageIsTheGrayRows) {
  const std::vector<std::uint8_t> gray = {1, 2, 3, 4, 5, 6};
  sensor_msgs::msg::Image image;
  fill_image(image, ros_header(0, "cam"), gray.data(), 3, 2);
  EXPECT_EQ(image.encoding, "mono8");
  EXPECT_EQ(image.step, 3u);
  EXPECT_EQ(image.data, gray);
  EXPECT_EQ(image.header.frame_id, "cam");
}

}  // namespace
