#pragma once
/// @file
/// @brief Bayer demosaicing by bilinear interpolation, and the fused Bayer -> gray 'lightness'.
///
/// Pattern names give the colours of the top-left 2x2 block row by row: RGGB means R at
/// (0,0), G at (1,0) and (0,1), B at (1,1). OpenCV names its conversion codes after the
/// second row instead, so (checked in tests/stereo/demosaic_test.cpp):
///   rggb = cv::COLOR_BayerBG2BGR, bggr = cv::COLOR_BayerRG2BGR,
///   grbg = cv::COLOR_BayerGB2BGR, gbrg = cv::COLOR_BayerGR2BGR.
/// Interpolation: a missing colour is the rounded mean of its 2 or 4 nearest samples of that
/// colour ((a+b+1)>>1, (a+b+c+d+2)>>2), as OpenCV does. Borders mirror (reflect-101), which
/// keeps the Bayer phase, so border pixels are interpolated like the others.

#include <string_view>

#include "stereo/image_view.hpp"
#include "stereo/isa.hpp"

namespace stereo {

class ThreadPool;

/// @brief The colour order of the top-left 2x2 block.
enum class BayerPattern { rggb, bggr, grbg, gbrg };

/// @brief "rggb", "bggr", "grbg", "gbrg" (case-insensitive).  @throws Error naming the value.
BayerPattern parse_bayer_pattern(std::string_view name);
std::string_view to_string(BayerPattern pattern);
/// @brief The OpenCV code (cv::COLOR_Bayer..2BGR) that decodes `pattern`.
int opencv_bayer_to_bgr_code(BayerPattern pattern);

/// @brief Bayer -> BGR, bilinear; rows split over `pool` when given. @throws Error when sizes differ or are below 2x2.
void demosaic_bilinear(ConstGrayView bayer, BayerPattern pattern, BgrView bgr, Isa isa = Isa::automatic,
                       ThreadPool* pool = nullptr);
/// @brief Bayer -> gray as lightness (max(R,G,B) + min(R,G,B)) / 2 (rounded down), with R, G, B
/// from the same bilinear interpolation, in one pass without an intermediate colour image.
void demosaic_gray_lightness(ConstGrayView bayer, BayerPattern pattern, GrayView gray, Isa isa = Isa::automatic,
                             ThreadPool* pool = nullptr);

/// @brief cv::Mat forms (CV_8UC1 in, CV_8UC3 / CV_8UC1 out, allocated as needed).
void demosaic_bilinear(const cv::Mat& bayer, BayerPattern pattern, cv::Mat& bgr, Isa isa = Isa::automatic,
                       ThreadPool* pool = nullptr);
void demosaic_gray_lightness(const cv::Mat& bayer, BayerPattern pattern, cv::Mat& gray, Isa isa = Isa::automatic,
                             ThreadPool* pool = nullptr);

}  // namespace stereo

namespace stereo {
/// @brief The inverse for synthetic sources: samples a BGR image (CV_8UC3) into a Bayer mosaic.
cv::Mat mosaic_bayer(const cv::Mat& bgr, BayerPattern pattern);
}  // namespace stereo
