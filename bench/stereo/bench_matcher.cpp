// bench_matcher: the census matcher alone (matching of precomputed features: cost, box
// aggregation, both winner-take-alls, uniqueness, LR check, subpixel) on the synthetic
// 1440x1080 scene of bench_stereo, repeated; prints the minimum, first quartile and median
// of its time and the time per pixel and disparity, then the time of the feature stage alone
// (compute_features of both images, each frame before the matching). Public API only, so ab_matcher.sh can
// build it against another commit's stereo_core and run the two alternately.
//
//   bench_matcher [--frames N=12] [--threads T=2] [--disparities D=128] [--window W=9]
//                 [--size WxH=1440x1080] [--isa automatic|scalar|avx2|avx512|avx512_bitalg]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereo/census_matcher.hpp"
#include "stereo/synthetic_scene.hpp"

#include "bench_scene.hpp"

int main(int argc, char** argv) {
  int frames = 12, threads = 2, disparities = 128, window = 9, width = 1440, height = 1080;
  stereo::Isa isa = stereo::Isa::automatic;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    auto number = [&](int& out) {
      char* end = nullptr;
      const long n = v ? std::strtol(v, &end, 10) : 0;
      if (!v || *end != '\0' || n <= 0) {
        std::fprintf(stderr, "%s: expected a positive integer, got '%s'\n", a.c_str(), v ? v : "");
        std::exit(2);
      }
      out = static_cast<int>(n);
      ++i;
    };
    if (a == "--frames")
      number(frames);
    else if (a == "--threads")
      number(threads);
    else if (a == "--disparities")
      number(disparities);
    else if (a == "--window")
      number(window);
    else if (a == "--size" && v && std::sscanf(v, "%dx%d", &width, &height) == 2 && width > 0 && height > 0)
      ++i;
    else if (a == "--isa" && v) {
      try {
        isa = stereo::parse_isa(v);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "--isa: %s\n", e.what());
        return 2;
      }
      ++i;
    } else {
      std::fprintf(
          stderr,
          "usage: %s [--frames N] [--threads T] [--disparities D] [--window W] [--size WxH] [--isa NAME]\n",
          argv[0]);
      return 2;
    }
  }
  try {
    const stereo::SyntheticSceneOptions so = bench::scene_options(cv::Size(width, height));
    const stereo::SyntheticScene scene = stereo::make_random_dot_scene(so);
    stereo::MatcherParameters p;
    p.num_disparities = disparities;
    p.window_size = window;
    p.threads = threads;
    p.speckle_window = 0;
    stereo::CensusMatcher m(p, {}, isa);
    stereo::FeatureImage fl, fr;
    cv::Mat disp(so.size, CV_16UC1);
    std::vector<double> t, tf;
    for (int f = 0; f < frames + 2; ++f) {
      const auto f0 = std::chrono::steady_clock::now();
      m.compute_features(stereo::view<const std::uint8_t>(scene.left), fl);
      m.compute_features(stereo::view<const std::uint8_t>(scene.right), fr);
      const double features_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - f0).count();
      m.match(fl, fr, stereo::view<std::uint16_t>(disp));
      if (f < 2) continue;  // two warm-up frames
      t.push_back(m.timings().matching);
      tf.push_back(features_ms);
    }
    std::sort(t.begin(), t.end());
    std::sort(tf.begin(), tf.end());
    const double pd = static_cast<double>(width) * height * disparities;
    std::printf(
        "matching_ms min %.2f q1 %.2f median %.2f  ns_per_px_d %.4f  (%dx%d, %d disparities, window %d, %d "
        "threads, %s, %d frames)\n",
        t[0], t[t.size() / 4], t[t.size() / 2], t[0] * 1e6 / pd, width, height, disparities, window, threads,
        stereo::to_string(stereo::resolve_isa(isa)).c_str(), frames);
    std::printf("features_ms min %.2f median %.2f  (compute_features of both images into feature images)\n", tf[0],
                tf[tf.size() / 2]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_matcher: %s\n", e.what());
    return 1;
  }
}
