#pragma once
/// @file disparity_image.hpp
/// @brief What people look at: colour-mapped disparity, side-by-side preview, PLY point
/// cloud, and the reprojection matrix used for it. Shared by the transfer component and the
/// stereo-eval tool so their colours agree.

#include <filesystem>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace stereo::pipeline {

/// @brief KITTI CV_16UC1 (d * 256, 0 = invalid) or CV_32FC1 (pixels, 0 = invalid) ->
/// CV_8UC3 with cv::COLORMAP_JET over [min_d, max_d]; invalid pixels are black.
/// Thread-safety: pure functions; all of this file may be used from any thread.
cv::Mat colorize_disparity(const cv::Mat& disparity, double min_d, double max_d);

/// @brief Gray left image | colour disparity, side by side (CV_8UC3).
cv::Mat side_by_side(const cv::Mat& left_gray, const cv::Mat& color_disparity);

/// @brief Q for an ideal rectified pair without a calibration file: focal `focal_px`,
/// baseline `baseline` (the point cloud's unit), principal point at the image centre, so
/// Z = focal * baseline / d.
Eigen::Matrix4d default_reprojection(cv::Size size, double focal_px, double baseline);

/// @brief Writes a binary little-endian PLY of the valid pixels: x y z (float, reprojected
/// by Q as cv::reprojectImageTo3D does) and the gray value as r g b. Points with Z <= 0 or
/// Z > max_z (max_z > 0) are left out. @return the number of points.
/// @throws std::runtime_error naming the file when it cannot be written.
std::size_t write_ply(const std::filesystem::path& file, const cv::Mat& kitti, const cv::Mat& left_gray,
                      const Eigen::Matrix4d& q, double max_z = 0);

/// @brief cv::imwrite that throws std::runtime_error naming the file on failure.
void write_image(const std::filesystem::path& file, const cv::Mat& image);

}  // namespace stereo::pipeline
