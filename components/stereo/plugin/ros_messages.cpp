#include "ros_messages.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

namespace stereo::pipeline {

RectifiedCamera RectifiedCamera::from_q(const Eigen::Matrix4d& q) noexcept {
  RectifiedCamera c;
  c.f = q(2, 3);
  c.cx = -q(0, 3);
  c.cy = -q(1, 3);
  c.baseline = q(3, 2) != 0 ? 1.0 / q(3, 2) : 0.0;
  return c;
}

std_msgs::msg::Header ros_header(std::int64_t realtime_ns, const std::string& frame_id) {
  std_msgs::msg::Header h;
  const std::int64_t ns = std::max<std::int64_t>(realtime_ns, 0);
  h.stamp.sec = static_cast<std::int32_t>(ns / 1'000'000'000);
  h.stamp.nanosec = static_cast<std::uint32_t>(ns % 1'000'000'000);
  h.frame_id = frame_id;
  return h;
}

void fill_image(sensor_msgs::msg::Image& image, const std_msgs::msg::Header& header, const std::uint8_t* gray,
                int width, int height) {
  const auto bytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  image.header = header;
  image.height = static_cast<std::uint32_t>(height);
  image.width = static_cast<std::uint32_t>(width);
  image.encoding = "mono8";
  image.is_bigendian = 0;
  image.step = static_cast<std::uint32_t>(width);
  image.data.resize(bytes);
  std::memcpy(image.data.data(), gray, bytes);
}

void fill_camera_info(sensor_msgs::msg::CameraInfo& info, const std_msgs::msg::Header& header, int width,
                      int height, const RectifiedCamera& c) {
  info.header = header;
  info.height = static_cast<std::uint32_t>(height);
  info.width = static_cast<std::uint32_t>(width);
  info.distortion_model = "plumb_bob";
  info.d.assign(5, 0.0);
  info.k = {c.f, 0, c.cx, 0, c.f, c.cy, 0, 0, 1};
  info.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.p = {c.f, 0, c.cx, 0, 0, c.f, c.cy, 0, 0, 0, 1, 0};
  info.binning_x = 0;
  info.binning_y = 0;
  info.roi = {};  // the full image
}

void fill_disparity_image(stereo_msgs::msg::DisparityImage& out, const std_msgs::msg::Header& header,
                          const std::uint16_t* kitti, int width, int height, int min_disparity,
                          int num_disparities, float delta_d, const RectifiedCamera& camera) {
  out.header = header;
  auto& image = out.image;
  image.header = header;
  image.height = static_cast<std::uint32_t>(height);
  image.width = static_cast<std::uint32_t>(width);
  image.encoding = "32FC1";
  image.is_bigendian = 0;
  image.step = static_cast<std::uint32_t>(width) * 4;
  image.data.resize(static_cast<std::size_t>(image.step) * static_cast<std::size_t>(height));
  const float invalid = static_cast<float>(min_disparity - 1);
  int x0 = width, y0 = height, x1 = -1, y1 = -1;
  std::uint8_t* row_bytes = image.data.data();
  for (int y = 0; y < height; ++y, row_bytes += image.step) {
    const std::uint16_t* d = kitti + static_cast<std::size_t>(y) * static_cast<std::size_t>(width);
    bool any = false;
    for (int x = 0; x < width; ++x) {
      const float value = d[x] == 0 ? invalid : static_cast<float>(d[x]) / 256.0f;
      std::memcpy(row_bytes + static_cast<std::size_t>(x) * 4, &value, 4);  // little-endian hosts only
      if (d[x] != 0) {
        any = true;
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
      }
    }
    if (any) {
      y0 = std::min(y0, y);
      y1 = y;
    }
  }
  out.valid_window = {};
  if (x1 >= 0) {
    out.valid_window.x_offset = static_cast<std::uint32_t>(x0);
    out.valid_window.y_offset = static_cast<std::uint32_t>(y0);
    out.valid_window.width = static_cast<std::uint32_t>(x1 - x0 + 1);
    out.valid_window.height = static_cast<std::uint32_t>(y1 - y0 + 1);
  }
  out.f = static_cast<float>(camera.f);
  out.t = static_cast<float>(camera.baseline);
  out.min_disparity = static_cast<float>(min_disparity);
  out.max_disparity = static_cast<float>(min_disparity + num_disparities - 1);
  out.delta_d = delta_d;
}

std::size_t fill_point_cloud(sensor_msgs::msg::PointCloud2& cloud, const std_msgs::msg::Header& header,
                             const std::uint16_t* kitti, const std::uint8_t* gray, int width, int height,
                             const Eigen::Matrix4d& q, double max_z) {
  static_assert(std::endian::native == std::endian::little, "PointCloud2 is written little-endian");
  cloud.header = header;
  if (cloud.fields.size() != 4) {
    cloud.fields.clear();
    for (const char* name : {"x", "y", "z", "rgb"}) {
      sensor_msgs::msg::PointField field;
      field.name = name;
      field.offset = static_cast<std::uint32_t>(cloud.fields.size() * 4);
      field.datatype = sensor_msgs::msg::PointField::FLOAT32;
      field.count = 1;
      cloud.fields.push_back(std::move(field));
    }
  }
  cloud.is_bigendian = false;
  cloud.point_step = 16;
  cloud.height = 1;
  cloud.is_dense = true;  // only valid points
  cloud.data.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 16);
  const Eigen::Matrix4f qf = q.cast<float>();
  std::size_t n = 0;
  std::uint8_t* out = cloud.data.data();
  for (int y = 0; y < height; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(width);
    for (int x = 0; x < width; ++x) {
      const std::uint16_t d = kitti[row + static_cast<std::size_t>(x)];
      if (d == 0) continue;
      const Eigen::Vector4f h =
          qf * Eigen::Vector4f(static_cast<float>(x), static_cast<float>(y), d / 256.0f, 1.0f);
      if (h.w() == 0) continue;
      const Eigen::Vector3f p = h.head<3>() / h.w();
      if (!(p.z() > 0) || (max_z > 0 && p.z() > max_z)) continue;
      const std::uint32_t g = gray[row + static_cast<std::size_t>(x)];
      const float point[4] = {p.x(), p.y(), p.z(), std::bit_cast<float>((g << 16) | (g << 8) | g)};
      std::memcpy(out + n * 16, point, 16);
      ++n;
    }
  }
  cloud.data.resize(n * 16);
  cloud.width = static_cast<std::uint32_t>(n);
  cloud.row_step = static_cast<std::uint32_t>(n * 16);
  return n;
}

}  // namespace stereo::pipeline
