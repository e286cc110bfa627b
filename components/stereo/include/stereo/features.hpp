#pragma once
/// @file
/// @brief Per-pixel matching features: intensity, Sobel gradients and a 5x5 census code.

#include <cstdint>
#include <vector>

#include "stereo/image_view.hpp"
#include "stereo/isa.hpp"

namespace stereo {

class ThreadPool;

/// @brief The features of one image, one value per pixel in row-major planes:
/// - intensity: the gray value (0..255);
/// - gradient_x: horizontal Sobel (uses the left and right neighbour columns) / 4, floor, clamped to
///   [-128, 127] (a signed byte: the matcher computes its costs 64 pixels per AVX-512 operation);
/// - gradient_y: vertical Sobel / 4, floor, clamped to [-128, 127];
/// - census: 5x5 census, 24 bits; bit k is set when the k-th neighbour (row-major order, centre
///   skipped) is darker than the centre.
/// Borders replicate the edge pixels.
/// @note A plain value; const access from several threads is safe.
struct FeatureImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> intensity;
  std::vector<std::int16_t> gradient_x;
  std::vector<std::int16_t> gradient_y;
  std::vector<std::uint32_t> census;

  void resize(int w, int h);
  std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x); }
};

/// @brief Computes all features of `gray`, vectorised, in row bands over `pool` when given.
void compute_features(ConstGrayView gray, FeatureImage& out, Isa isa = Isa::automatic, ThreadPool* pool = nullptr);

}  // namespace stereo
