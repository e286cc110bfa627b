#include "disparity_image.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace stereo::pipeline {

cv::Mat colorize_disparity(const cv::Mat& disparity, double min_d, double max_d) {
  cv::Mat pixels;
  if (disparity.type() == CV_16UC1) disparity.convertTo(pixels, CV_32F, 1.0 / 256.0);
  else disparity.convertTo(pixels, CV_32F);
  const double range = max_d > min_d ? max_d - min_d : 1.0;
  cv::Mat scaled;
  pixels.convertTo(scaled, CV_8U, 255.0 / range, -min_d * 255.0 / range);
  cv::Mat color;
  cv::applyColorMap(scaled, color, cv::COLORMAP_JET);
  color.setTo(cv::Scalar::all(0), pixels <= 0);
  return color;
}

cv::Mat side_by_side(const cv::Mat& left_gray, const cv::Mat& color_disparity) {
  cv::Mat left_bgr, out;
  cv::cvtColor(left_gray, left_bgr, cv::COLOR_GRAY2BGR);
  cv::hconcat(left_bgr, color_disparity, out);
  return out;
}

Eigen::Matrix4d default_reprojection(cv::Size size, double focal_px, double baseline) {
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q(0, 0) = 1;
  q(0, 3) = -(size.width - 1) / 2.0;
  q(1, 1) = 1;
  q(1, 3) = -(size.height - 1) / 2.0;
  q(2, 3) = focal_px;
  q(3, 2) = 1.0 / baseline;  // W = d / B, so Z = f / W = f * B / d
  return q;
}

std::size_t write_ply(const std::filesystem::path& file, const cv::Mat& kitti, const cv::Mat& left_gray,
                      const Eigen::Matrix4d& q, double max_z) {
  struct Point {
    float x, y, z;
    std::uint8_t r, g, b;
  } __attribute__((packed));
  static_assert(sizeof(Point) == 15);
  std::vector<Point> points;
  points.reserve(kitti.total() / 2);
  const Eigen::Matrix4f qf = q.cast<float>();
  for (int y = 0; y < kitti.rows; ++y) {
    const auto* d = kitti.ptr<std::uint16_t>(y);
    const auto* g = left_gray.ptr<std::uint8_t>(y);
    for (int x = 0; x < kitti.cols; ++x) {
      if (d[x] == 0) continue;
      const Eigen::Vector4f h = qf * Eigen::Vector4f(static_cast<float>(x), static_cast<float>(y), d[x] / 256.0f, 1.0f);
      if (h.w() == 0) continue;
      const Eigen::Vector3f p = h.head<3>() / h.w();
      if (!(p.z() > 0) || (max_z > 0 && p.z() > max_z)) continue;
      points.push_back({p.x(), p.y(), p.z(), g[x], g[x], g[x]});
    }
  }
  std::ofstream out(file, std::ios::binary);
  if (!out) throw std::runtime_error("point cloud '" + file.string() + "': cannot write it");
  out << "ply\nformat binary_little_endian 1.0\ncomment stereo pipeline (compage)\nelement vertex " << points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  out.write(reinterpret_cast<const char*>(points.data()), static_cast<std::streamsize>(points.size() * sizeof(Point)));
  if (!out) throw std::runtime_error("point cloud '" + file.string() + "': write failed");
  return points.size();
}

void write_image(const std::filesystem::path& file, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(file.string(), image);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("image '" + file.string() + "': cannot write it (" + e.msg + ")");
  }
  if (!ok) throw std::runtime_error("image '" + file.string() + "': cannot write it");
}

}  // namespace stereo::pipeline
