// bench_stereo: the census pipeline stage by stage at 1.5 MP, next to cv::StereoBM and
// cv::StereoSGBM (MODE_SGBM_3WAY) measured in the same run on the same input, and the
// Middlebury evaluation of all three backends on Aloe.
//
//   bench_stereo [--frames N] [--threads T] [--isa automatic|scalar|avx2|avx512|avx512_bitalg]
//                [--data DIR] [--aloe-disparities 224] [--window 9]
//                [--cost CW,IW,IC,GW,GC]   (stereo::CensusCost: census weight, intensity weight and
//                                          cap, gradient weight and cap; default 2,0,32,1,32)
//   bench_stereo --write-calibration FILE    writes the calibration of (a) (1440x1080, focal 1200 px,
//                                            baseline 0.1, radial distortion) and exits: the pipeline
//                                            benchmark (bench_pipeline.sh) rectifies with it
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo/census_matcher.hpp"
#include "stereo/demosaic.hpp"
#include "stereo/evaluation.hpp"
#include "stereo/image_io.hpp"
#include "stereo/opencv_bm_matcher.hpp"
#include "stereo/opencv_sgbm_matcher.hpp"
#include "stereo/rectifier.hpp"
#include "stereo/synthetic_scene.hpp"

#include "bench_scene.hpp"
#include "stereo/thread_pool.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// CPU time of the whole process (all threads, OpenCV's included), in milliseconds: on a shared
// machine it shows the work done, where wall time also shows what other processes took.
double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

template <typename F>
double time_median(int runs, F&& f, double* cpu = nullptr) {
  std::vector<double> t, c;
  for (int i = 0; i < runs; ++i) {
    const auto a = Clock::now();
    const double c0 = cpu_ms();
    f();
    c.push_back(cpu_ms() - c0);
    t.push_back(ms(a, Clock::now()));
  }
  if (cpu) *cpu = median(c);
  return median(t);
}

}  // namespace

// The calibration of (a): what a 1.5 MP camera pair with mild radial distortion would have.
stereo::StereoCalibration bench_calibration(cv::Size size) {
  stereo::StereoCalibration calib = stereo::StereoCalibration::ideal(size, 1200.0, 0.1);
  calib.D1 = (cv::Mat_<double>(1, 5) << -0.05, 0.01, 0, 0, 0);
  calib.D2 = (cv::Mat_<double>(1, 5) << -0.05, 0.01, 0, 0, 0);
  calib.rectify();
  return calib;
}

int main(int argc, char** argv) {
  int frames = 15, threads = 2, aloe_disparities = 224, window = 9;
  stereo::Isa isa = stereo::Isa::automatic;
  stereo::CensusCost cost;
  std::string data = STEREO_BENCH_DATA;
  std::string command = argv[0];
  for (int i = 1; i < argc; ++i) {
    command += std::string(" ") + argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", argv[i]);
        std::exit(2);
      }
      command += std::string(" ") + argv[i + 1];
      return argv[++i];
    };
    const std::string a = argv[i];
    if (a == "--frames")
      frames = std::stoi(next());
    else if (a == "--threads")
      threads = std::stoi(next());
    else if (a == "--isa")
      isa = stereo::parse_isa(next());
    else if (a == "--data")
      data = next();
    else if (a == "--aloe-disparities")
      aloe_disparities = std::stoi(next());
    else if (a == "--window")
      window = std::stoi(next());
    else if (a == "--write-calibration") {
      const std::string file = next();
      try {
        bench_calibration({1440, 1080}).save(file);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
      }
      std::printf("wrote %s\n", file.c_str());
      return 0;
    }
    else if (a == "--cost") {
      const std::string v = next();
      char end = 0;
      if (std::sscanf(v.c_str(), "%d,%d,%d,%d,%d%c", &cost.census_weight, &cost.intensity_weight, &cost.intensity_cap,
                      &cost.gradient_weight, &cost.gradient_cap, &end) != 5) {
        std::fprintf(stderr, "--cost: expected five integers CW,IW,IC,GW,GC, got '%s'\n", v.c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr,
                   "usage: %s [--frames N] [--threads T] [--isa NAME] [--data DIR] [--aloe-disparities D] "
                   "[--window W] [--cost CW,IW,IC,GW,GC] | --write-calibration FILE\n",
                   argv[0]);
      return 2;
    }
  }
  try {
    cv::setNumThreads(threads);
    const stereo::Isa resolved = stereo::resolve_isa(isa);
    std::printf(
        "`%s`\n\nISA %s, %d threads, OpenCV %s with %d threads, median of %d frames; census cost %d x hamming + "
        "%d x min(|dI|, %d) + %d x min(|dGx| + |dGy|, %d).\n\n",
        command.c_str(), stereo::to_string(resolved).c_str(), threads, CV_VERSION, cv::getNumThreads(), frames,
        cost.census_weight, cost.intensity_weight, cost.intensity_cap, cost.gradient_weight, cost.gradient_cap);

    // ---- (a) 1440 x 1080 Bayer, 128 disparities, the whole chain -------------------------
    const cv::Size size(1440, 1080);
    const stereo::SyntheticSceneOptions so = bench::scene_options(size);
    const stereo::SyntheticScene scene = stereo::make_random_dot_scene(so);
    cv::Mat bgr_l, bgr_r;
    cv::cvtColor(scene.left, bgr_l, cv::COLOR_GRAY2BGR);
    cv::cvtColor(scene.right, bgr_r, cv::COLOR_GRAY2BGR);
    const cv::Mat bayer_l = stereo::mosaic_bayer(bgr_l, stereo::BayerPattern::rggb);
    const cv::Mat bayer_r = stereo::mosaic_bayer(bgr_r, stereo::BayerPattern::rggb);
    const stereo::StereoCalibration calib = bench_calibration(size);
    const stereo::Rectifier rectifier(calib, threads, resolved);
    stereo::ThreadPool pool(threads);
    stereo::MatcherParameters mp;
    mp.num_disparities = 128;
    mp.window_size = window;
    mp.threads = threads;
    mp.speckle_window = 0;  // the FPGA chain has no speckle filter
    stereo::CensusMatcher census(mp, cost, resolved);
    cv::Mat gray_l(size, CV_8UC1), gray_r(size, CV_8UC1), rect_l(size, CV_8UC1), rect_r(size, CV_8UC1),
        disp(size, CV_16UC1);
    std::vector<double> t_demosaic, t_rectify, t_features, t_matching, t_total, c_total;
    for (int f = 0; f < frames + 2; ++f) {
      const auto t0 = Clock::now();
      const double c0 = cpu_ms();
      stereo::demosaic_gray_lightness(bayer_l, stereo::BayerPattern::rggb, gray_l, resolved, &pool);
      stereo::demosaic_gray_lightness(bayer_r, stereo::BayerPattern::rggb, gray_r, resolved, &pool);
      const auto t1 = Clock::now();
      rectifier.rectify(gray_l, gray_r, rect_l, rect_r);
      const auto t2 = Clock::now();
      census.compute(rect_l, rect_r, disp);
      const auto t3 = Clock::now();
      const double c3 = cpu_ms();
      if (f < 2) continue;  // warm-up
      c_total.push_back(c3 - c0);
      t_demosaic.push_back(ms(t0, t1));
      t_rectify.push_back(ms(t1, t2));
      t_features.push_back(census.timings().features);
      t_matching.push_back(census.timings().matching);
      t_total.push_back(ms(t0, t3));
    }
    stereo::MatcherParameters cvp = mp;
    cvp.uniqueness_ratio = 10;
    stereo::OpenCvBmMatcher bm(cvp);
    stereo::OpenCvSgbmMatcher sgbm(cvp);
    cv::Mat d_bm, d_sgbm;
    const int cv_runs = std::max(3, frames / 3);
    bm.compute(rect_l, rect_r, d_bm);
    double bm_cpu = 0, sgbm_cpu = 0;
    const double bm_ms = time_median(
        cv_runs, [&] { bm.compute(rect_l, rect_r, d_bm); }, &bm_cpu);
    const double sgbm_ms = time_median(
        cv_runs, [&] { sgbm.compute(rect_l, rect_r, d_sgbm); }, &sgbm_cpu);
    const double total_cpu = median(c_total);
    const double total = median(t_total);
    const stereo::Evaluation syn = stereo::evaluate(disp, scene.disparity);
    std::printf("### (a) synthetic 1440x1080 Bayer (RGGB), 128 disparities, window %d\n\n", window);
    std::printf("| stage | ms |\n|---|---:|\n");
    std::printf("| demosaic + gray lightness (2 images) | %.2f |\n", median(t_demosaic));
    std::printf("| rectification, own remap (2 images) | %.2f |\n", median(t_rectify));
    std::printf("| features: intensity, Sobel x/y, census 5x5 (2 images) | %.2f |\n", median(t_features));
    std::printf(
        "| matching: cost, box aggregation, L->R + R->L WTA, uniqueness, LR check, subpixel | %.2f |\n",
        median(t_matching));
    std::printf("| **census end-to-end** (target < 50) | **%.2f** |\n", total);
    std::printf("| census pipeline throughput, one frame after the other (frames/s) | %.1f |\n",
                1000.0 / total);
    std::printf("| cv::StereoBM on the rectified pair, same run | %.2f |\n", bm_ms);
    std::printf("| cv::StereoSGBM MODE_SGBM_3WAY on the rectified pair, same run | %.2f |\n", sgbm_ms);
    std::printf("| census end-to-end / StereoBM (target < 0.6) | %.2f |\n", total / bm_ms);
    std::printf("| census end-to-end / StereoSGBM | %.2f |\n", total / sgbm_ms);
    std::printf(
        "| CPU time (all threads): census end-to-end / StereoBM / StereoSGBM | %.1f / %.1f / %.1f |\n",
        total_cpu, bm_cpu, sgbm_cpu);
    std::printf("| CPU time: census end-to-end / StereoBM | %.2f |\n\n", total_cpu / bm_cpu);
    std::printf(
        "Synthetic scene (through the distortion+rectification, so only indicative): density %.1f%%, bad-2 "
        "%.2f%%.\n\n",
        100 * syn.density, 100 * syn.bad2);

    // ---- (b) Aloe at native size ------------------------------------------------------------
    const cv::Mat aloe_l = stereo::read_image(data + "/aloeL.jpg");
    const cv::Mat aloe_r = stereo::read_image(data + "/aloeR.jpg");
    const cv::Mat gt = stereo::read_image(data + "/aloeGT.png", -1);
    stereo::MatcherParameters ap;
    ap.num_disparities = aloe_disparities;
    ap.window_size = window;
    ap.threads = threads;
    ap.uniqueness_ratio = 10;
    ap.lr_tolerance = 1;
    ap.speckle_window = 100;
    ap.speckle_range = 2;
    stereo::MatcherParameters bp = ap;
    stereo::CensusMatcher c_aloe(ap, cost, resolved);
    stereo::OpenCvBmMatcher bm_aloe(bp);
    stereo::OpenCvSgbmMatcher sgbm_aloe(bp);
    std::printf("### (b) Aloe %dx%d, %d disparities, window %d, uniqueness %d, LR %d, speckle %d/%d\n\n",
                aloe_l.cols, aloe_l.rows, ap.num_disparities, ap.window_size, ap.uniqueness_ratio,
                ap.lr_tolerance, ap.speckle_window, ap.speckle_range);
    std::printf(
        "| backend | ms | bad-1 | bad-2 | density | bad-2 with invalid |\n|---|---:|---:|---:|---:|---:|\n");
    struct Row {
      const char* name;
      stereo::Matcher* m;
    };
    double census_b2i = 0, sgbm_b2i = 0, census_ms = 0, bm_aloe_ms = 0, sgbm_aloe_ms = 0;
    for (Row r : {Row{"census", &c_aloe}, Row{"opencv-bm", &bm_aloe}, Row{"opencv-sgbm", &sgbm_aloe}}) {
      cv::Mat d;
      r.m->compute(aloe_l, aloe_r, d);
      const double t = time_median(3, [&] { r.m->compute(aloe_l, aloe_r, d); });
      const stereo::Evaluation e = stereo::evaluate(d, gt);
      std::printf("| %s | %.1f | %.1f%% | %.1f%% | %.1f%% | %.1f%% |\n", r.name, t, 100 * e.bad1,
                  100 * e.bad2, 100 * e.density, 100 * e.bad2_with_invalid);
      if (r.m == &c_aloe) {
        census_b2i = e.bad2_with_invalid;
        census_ms = t;
      }
      if (r.m == &bm_aloe) bm_aloe_ms = t;
      if (r.m == &sgbm_aloe) {
        sgbm_b2i = e.bad2_with_invalid;
        sgbm_aloe_ms = t;
      }
      if (const char* out = std::getenv("STEREO_BENCH_OUT")) {
        cv::Mat vis;
        d.convertTo(vis, CV_8U, 255.0 / (256.0 * ap.num_disparities));
        cv::applyColorMap(vis, vis, cv::COLORMAP_JET);
        cv::imwrite(std::string(out) + "/aloe_" + r.name + ".png", vis);
      }
    }
    std::printf(
        "\nAloe: census / BM time %.2f, census / SGBM time %.2f; census bad-2-with-invalid %.1f%% vs SGBM "
        "%.1f%% "
        "(target: at or below SGBM).\n",
        census_ms / bm_aloe_ms, census_ms / sgbm_aloe_ms, 100 * census_b2i, 100 * sgbm_b2i);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_stereo: %s\n", e.what());
    return 1;
  }
  return 0;
}
