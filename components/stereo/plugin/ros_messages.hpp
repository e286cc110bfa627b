#pragma once
/// @file ros_messages.hpp
/// @brief The transfer's ROS 2 outputs, built from a result frame: the rectified left image
/// (sensor_msgs/Image, mono8), its sensor_msgs/CameraInfo, the stereo_msgs/DisparityImage
/// (32FC1) and the reprojected points (sensor_msgs/PointCloud2, x y z rgb as FLOAT32).
/// The fill functions reuse the messages' buffers, so a message kept from frame to frame
/// allocates only when the image grows.
/// Thread-safety: pure functions of their arguments; any thread.

#include <cstddef>
#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <sensor_msgs/msg/CameraInfo.hpp>
#include <sensor_msgs/msg/Image.hpp>
#include <sensor_msgs/msg/PointCloud2.hpp>
#include <std_msgs/msg/Header.hpp>
#include <stereo_msgs/msg/DisparityImage.hpp>

namespace stereo::pipeline {

/// @brief The rectified left camera as the reprojection matrix Q of cv::stereoRectify
/// (CALIB_ZERO_DISPARITY) describes it: Q = [1 0 0 -cx; 0 1 0 -cy; 0 0 0 f; 0 0 1/B 0], so the
/// left projection is P1 = [f 0 cx 0; 0 f cy 0; 0 0 1 0] and Z = f B / d.
struct RectifiedCamera {
  double f = 0, cx = 0, cy = 0, baseline = 0;
  static RectifiedCamera from_q(const Eigen::Matrix4d& q) noexcept;
};

/// @brief A std_msgs/Header of `frame_id` stamped `realtime_ns` (CLOCK_REALTIME).
std_msgs::msg::Header ros_header(std::int64_t realtime_ns, const std::string& frame_id);

/// @brief mono8 image of `width` x `height` gray rows (`step` = width).
void fill_image(sensor_msgs::msg::Image& image, const std_msgs::msg::Header& header, const std::uint8_t* gray,
                int width, int height);

/// @brief The camera of the rectified image: plumb_bob with d = 0 (the image is rectified),
/// k = P1's 3x3, r = identity (the rectification is already applied: a ROS tool that
/// rectifies with K, D, R, P leaves this image as it is), p = P1.
void fill_camera_info(sensor_msgs::msg::CameraInfo& info, const std_msgs::msg::Header& header, int width,
                      int height, const RectifiedCamera& camera);

/// @brief 32FC1 disparity in pixels from KITTI (d * 256, 0 = invalid); invalid pixels are
/// min_disparity - 1, as stereo_image_proc writes them; f, t from `camera`, max_disparity =
/// min + num - 1, valid_window the bounding box of the valid pixels (empty: all zero).
void fill_disparity_image(stereo_msgs::msg::DisparityImage& out, const std_msgs::msg::Header& header,
                          const std::uint16_t* kitti, int width, int height, int min_disparity,
                          int num_disparities, float delta_d, const RectifiedCamera& camera);

/// @brief The valid pixels reprojected by Q (as cv::reprojectImageTo3D and the PLY writer do):
/// fields x y z rgb (FLOAT32, offsets 0 4 8 12; rgb is the float whose bits are 0x00RRGGBB, the
/// gray value in each), point_step 16, height 1, width = points, is_dense. Points with Z <= 0
/// or Z > max_z (max_z > 0) are left out. @return the number of points.
std::size_t fill_point_cloud(sensor_msgs::msg::PointCloud2& cloud, const std_msgs::msg::Header& header,
                             const std::uint16_t* kitti, const std::uint8_t* gray, int width, int height,
                             const Eigen::Matrix4d& q, double max_z);

}  // namespace stereo::pipeline
