#pragma once
// The synthetic scene bench_stereo and bench_matcher measure on: a random-dot background at
// disparity 10 and three planes at 40, 80 and 115 (the 1440x1080 layout; other sizes clip
// the planes). Public API only, so ab_matcher.sh can build bench_matcher against an older
// stereo_core.
#include <opencv2/core.hpp>

#include "stereo/synthetic_scene.hpp"

namespace bench {

inline stereo::SyntheticSceneOptions scene_options(cv::Size size) {
  stereo::SyntheticSceneOptions so;
  so.size = size;
  so.background_disparity = 10;
  so.planes = {{{200, 150, 500, 400}, 40}, {{700, 500, 550, 450}, 80}, {{450, 350, 300, 300}, 115}};
  return so;
}

}  // namespace bench
