#pragma once
/// @file lightness.hpp
/// @brief BGR -> gray by 'lightness', (max(R,G,B) + min(R,G,B)) / 2 rounded down: the same
/// rule as stereo_core's fused Bayer path (demosaic_gray_lightness), for sources that
/// deliver colour rather than a mosaic. stereo_core has no BGR form of it (yet).

#include <algorithm>
#include <cstdint>

#include "stereo/image_view.hpp"

namespace stereo::pipeline {

/// @brief gray(x, y) = (max + min) / 2 of bgr(x, y). Sizes must match (checked by the caller).
/// Thread-safety: a pure function; disjoint outputs may be written concurrently.
inline void bgr_to_gray_lightness(ConstBgrView bgr, GrayView gray) {
  for (int y = 0; y < bgr.height; ++y) {
    const auto* in = reinterpret_cast<const std::uint8_t*>(bgr.row(y));
    std::uint8_t* out = gray.row(y);
    // Plain byte loop over interleaved channels: gcc vectorises it at -O3.
    for (int x = 0; x < bgr.width; ++x) {
      const std::uint8_t b = in[3 * x], g = in[3 * x + 1], r = in[3 * x + 2];
      const unsigned hi = std::max(b, std::max(g, r));
      const unsigned lo = std::min(b, std::min(g, r));
      out[x] = static_cast<std::uint8_t>((hi + lo) >> 1);
    }
  }
}

}  // namespace stereo::pipeline
