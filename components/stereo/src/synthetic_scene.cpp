#include "stereo/synthetic_scene.hpp"

#include "stereo/error.hpp"

namespace stereo {
namespace {

// The texture of surface `layer` at surface coordinate (u, y): i.i.d.-looking random dots.
std::uint8_t texture(std::uint32_t seed, int layer, int u, int y) {
  std::uint32_t h = seed * 0x9E3779B1u ^ static_cast<std::uint32_t>(layer) * 0x85EBCA77u;
  h ^= static_cast<std::uint32_t>(u) * 0xC2B2AE3Du;
  h ^= static_cast<std::uint32_t>(y) * 0x27D4EB2Fu;
  h ^= h >> 15;
  h *= 0x2C1B3C6Du;
  h ^= h >> 12;
  h *= 0x297A2D39u;
  h ^= h >> 15;
  return static_cast<std::uint8_t>(h >> 24);
}

}  // namespace

SyntheticScene make_random_dot_scene(const SyntheticSceneOptions& options) {
  const cv::Size s = options.size;
  if (s.width < 8 || s.height < 8) throw Error("synthetic scene: size must be at least 8x8");
  std::vector<ScenePlane> planes = options.planes;
  const int bg = options.background_disparity;
  if (planes.empty()) {
    auto rect = [&](double x, double y, double w, double h) {
      return cv::Rect(static_cast<int>(x * s.width), static_cast<int>(y * s.height), static_cast<int>(w * s.width),
                      static_cast<int>(h * s.height));
    };
    planes = {{rect(0.15, 0.15, 0.30, 0.35), bg + 12}, {rect(0.50, 0.45, 0.35, 0.40), bg + 24},
              {rect(0.35, 0.30, 0.20, 0.30), bg + 36}};
  }
  // Layer 0 is the background, covering everything; 1.. are the planes.
  auto covers = [&](int layer, int u, int y) { return layer == 0 || planes[static_cast<std::size_t>(layer - 1)].rect.contains({u, y}); };
  auto disparity_of = [&](int layer) { return layer == 0 ? bg : planes[static_cast<std::size_t>(layer - 1)].disparity; };
  const int layers = static_cast<int>(planes.size()) + 1;
  // Front-most layer seen by the left camera at x, and by the right camera at xr.
  auto front_left = [&](int x, int y) {
    int best = 0;
    for (int k = 1; k < layers; ++k) {
      if (covers(k, x, y) && disparity_of(k) > disparity_of(best)) best = k;
    }
    return best;
  };
  auto front_right = [&](int xr, int y) {
    int best = 0;
    for (int k = 1; k < layers; ++k) {
      if (covers(k, xr + disparity_of(k), y) && disparity_of(k) > disparity_of(best)) best = k;
    }
    return best;
  };
  SyntheticScene out;
  out.left.create(s, CV_8UC1);
  out.right.create(s, CV_8UC1);
  out.disparity.create(s, CV_32FC1);
  out.visible.create(s, CV_8UC1);
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      const int k = front_left(x, y);
      const int d = disparity_of(k);
      out.left.at<std::uint8_t>(y, x) = texture(options.seed, k, x, y);
      out.disparity.at<float>(y, x) = static_cast<float>(d);
      const int xr = x - d;
      out.visible.at<std::uint8_t>(y, x) = (xr >= 0 && xr < s.width && front_right(xr, y) == k) ? 255 : 0;
      const int kr = front_right(x, y);
      out.right.at<std::uint8_t>(y, x) = texture(options.seed, kr, x + disparity_of(kr), y);
    }
  }
  return out;
}

}  // namespace stereo
