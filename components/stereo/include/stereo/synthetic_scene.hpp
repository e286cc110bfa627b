#pragma once
/// @file
/// @brief A random-dot stereo scene with exact ground truth, for tests and benchmarks.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace stereo {

/// @brief A fronto-parallel rectangle (in left-image coordinates) at an integer disparity.
struct ScenePlane {
  cv::Rect rect;
  int disparity = 0;
};

/// @brief What to draw: a background plane plus rectangles; the larger disparity is in front.
struct SyntheticSceneOptions {
  cv::Size size{640, 480};
  int background_disparity = 4;
  std::vector<ScenePlane> planes;  ///< empty: three default rectangles scaled to `size`
  std::uint32_t seed = 1;
};

/// @brief The rendered pair and its truth.
/// @note A plain value.
struct SyntheticScene {
  cv::Mat left, right;  ///< CV_8UC1, i.i.d. random dots fixed to each surface
  cv::Mat disparity;    ///< CV_32FC1, exact disparity of every left pixel
  cv::Mat visible;      ///< CV_8UC1, 255 where the left pixel is seen by the right camera
};

/// @brief Renders the scene. Each surface carries its own random texture, so the right image
/// is exact: right(x - d, y) = left(x, y) wherever that left pixel is visible.
SyntheticScene make_random_dot_scene(const SyntheticSceneOptions& options = {});

}  // namespace stereo
