#pragma once
/// @file
/// @brief Reading images with errors that name the file.

#include <filesystem>

#include <opencv2/core.hpp>

namespace stereo {

/// @brief cv::imread that throws. @param flags cv::IMREAD_* (default: 8-bit gray).
/// @throws Error naming the file when it is missing, unreadable or not an image.
/// @note Thread-safe.
cv::Mat read_image(const std::filesystem::path& path, int flags = 0);

}  // namespace stereo
