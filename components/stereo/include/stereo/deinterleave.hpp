#pragma once
/// @file
/// @brief Bumblebee-style raw streams: 2 or 3 sensors byte-interleaved in one image.
///
/// A raw row holds `width` pixel groups of n bytes (n = number of cameras); byte i of a group
/// belongs to camera `byte_to_camera[i]`. Drivers disagree on that order, hence the mapping.

#include <span>
#include <vector>

#include "stereo/image_view.hpp"

namespace stereo {

/// @brief Splits `raw` (width = n * cameras[0].width bytes) into the n camera images.
/// @param byte_to_camera a permutation of 0..n-1, n = 2 or 3.
/// @throws Error naming the parameter when the mapping is not a permutation, n is not 2 or 3,
/// or the sizes do not fit.
void deinterleave(ConstGrayView raw, std::span<const int> byte_to_camera, std::span<const GrayView> cameras);
/// @brief The inverse of deinterleave() (for tests and synthetic sources); round trip exact.
void interleave(std::span<const ConstGrayView> cameras, std::span<const int> byte_to_camera, GrayView raw);

/// @brief cv::Mat form: `raw` is CV_8UC1 with cols = n * width, or CV_8UCn; returns n CV_8UC1.
std::vector<cv::Mat> deinterleave(const cv::Mat& raw, std::span<const int> byte_to_camera);
/// @brief cv::Mat form of interleave(): returns CV_8UC1 with cols = n * width.
cv::Mat interleave(std::span<const cv::Mat> cameras, std::span<const int> byte_to_camera);

}  // namespace stereo
