// The whole pipeline through icom in threads of one process (compage::System): synthetic
// scene recovered where not occluded, the outputs written and readable, replicas whose
// results come back in order, the shipped configs valid.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "pipeline_support.hpp"
#include "stereo/deinterleave.hpp"
#include "stereo/evaluation.hpp"
#include "stereo/stereo_calibration.hpp"
#include "stereo/synthetic_scene.hpp"

namespace {

using namespace std::chrono_literals;
using stereo_test::TempDir;
using testing::HasSubstr;

std::string synthetic_system(const TempDir& dir, int frames, int replicas, const std::string& extra_acquisition = "") {
  return stereo_test::with_dir(
      "[system]\nname = " + test_support::unique_name("synth") +
          "\n"
          "[acquisition:cam]\nsource = synthetic\nwidth = 320\nheight = 240\nmin_disparity = "
          "4\nmax_disparity = 28\n"
          "format = gray\nground_truth = @DIR@/gt.png\nrate_hz = 50\ncount = " +
          std::to_string(frames) + "\n" + extra_acquisition +
          "out.frames = t/frames\n"
          "[stereo:match]\nreplicas = " +
          std::to_string(replicas) +
          "\nthreads = 1\nnum_disparities = 32\nin.frames = t/frames\nout.disparity = t/disparity\n"
          "[transfer:out]\noutput_dir = @DIR@/out\nexpect = " +
          std::to_string(frames) +
          "\nframes_csv = @DIR@/frames.csv\nreorder_timeout = 3s\nin.disparity = t/disparity\nout.results = "
          "t/results\n" +
          stereo_test::topics("1MiB", "1MiB"),
      dir.path());
}

// The raw-stream systems' stereo and transfer: byte map 2, 0, 1 (the left camera is byte 1),
// two frames written as KITTI PNGs.
std::string raw_chain() {
  return "[stereo:match]\nbyte_map = 2, 0, 1\nthreads = 1\nnum_disparities = 32\nin.frames = t/frames\n"
         "out.disparity = t/disparity\n"
         "[transfer:out]\noutput_dir = @DIR@/out\nwrite = kitti\nexpect = 2\nin.disparity = t/disparity\n"
         "out.results = t/results\n" +
         stereo_test::topics("1MiB", "1MiB");
}

void run_to_end(stereo_test::LoggedSystem& s) {
  s.system->start();
  ASSERT_TRUE(s.system->wait_for(120s)) << s.log();
  const auto report = s.system->stop();
  EXPECT_TRUE(report.clean()) << s.log();
}

std::vector<std::uint64_t> sequences(const std::filesystem::path& csv) {
  std::vector<std::uint64_t> out;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) out.push_back(std::stoull(line.substr(0, line.find(','))));
  return out;
}

TEST(Pipeline, SyntheticSceneIsRecoveredWhereNotOccluded) {
  TempDir dir;
  stereo_test::LoggedSystem s(stereo_test::config(synthetic_system(dir, 2, 1)));
  run_to_end(s);
  for (const char* name : {"disparity_000001.png", "disparity_color_000001.png", "preview_000001.png", "cloud_000001.ply",
                           "disparity_000002.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / name)) << name << "\n" << s.log();
  }
  const cv::Mat disparity = cv::imread((dir / "out/disparity_000002.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(disparity.empty());
  ASSERT_EQ(disparity.type(), CV_16UC1);
  ASSERT_EQ(disparity.size(), cv::Size(320, 240));
  const cv::Mat gt = cv::imread((dir / "gt.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(gt.type(), CV_16UC1);
  const stereo::Evaluation e = stereo::evaluate(disparity, gt, 256.0);
  // Visible pixels away from depth edges match exactly (within subpixel rounding); the
  // window straddles an edge for a few pixels, and the left border has no match.
  EXPECT_LT(e.bad1, 0.02) << "bad-1 " << e.bad1;
  EXPECT_GT(e.density, 0.85) << "density " << e.density;
  EXPECT_THAT(s.log(), HasSubstr("2 frame(s) delivered in order"));
  EXPECT_THAT(s.log(), HasSubstr("mean ms per frame"));
}

TEST(Pipeline, ReplicasShareTheFramesAndTheOrderIsRestored) {
  TempDir dir;
  // Which puller claims a frame is first come, first served: with 40 frames at 100 Hz both
  // replicas get some unless one of them is starved of CPU for the whole run (12 frames at 50
  // Hz under a loaded parallel ctest once went all to one).
  constexpr int kFrames = 40;
  auto text = synthetic_system(dir, kFrames, 2);
  text.replace(text.find("rate_hz = 50"), 12, "rate_hz = 100");
  // The reorder buffer gives a frame up when it is full: with the default 4 (40 ms at 100 Hz) a
  // replica preempted that long under a loaded CI run lost one, and expect = 40 never came. Room
  // for 24 results (the disparity topic holds 32), so only the 3 s timeout can give one up.
  text.replace(text.find("[transfer:out]\n"), 15, "[transfer:out]\nreorder_depth = 24\n");
  text.replace(text.find("max_held = 8"), 12, "max_held = 32");
  stereo_test::LoggedSystem s(stereo_test::config(text));
  run_to_end(s);
  const auto seq = sequences(dir / "frames.csv");
  ASSERT_EQ(seq.size(), static_cast<std::size_t>(kFrames)) << s.log();
  for (std::size_t i = 0; i < seq.size(); ++i) EXPECT_EQ(seq[i], i + 1);
  // Both replicas did work.
  EXPECT_THAT(s.log(), HasSubstr("[match#0] [info] ")) << s.log();
  EXPECT_THAT(s.log(), testing::ContainsRegex("match#0\\] \\[info\\] [1-9][0-9]* frame\\(s\\)"));
  EXPECT_THAT(s.log(), testing::ContainsRegex("match#1\\] \\[info\\] [1-9][0-9]* frame\\(s\\)"));
}

TEST(Pipeline, RawBayerStreamThroughTheWholeChain) {
  TempDir dir;
  const std::string text =
      stereo_test::with_dir("[system]\nname = " + test_support::unique_name("raw") +
                                "\n[acquisition:cam]\nsource = raw\nwidth = 320\nheight = 240\nmin_disparity "
                                "= 4\nmax_disparity = 28\n"
                                "cameras = 3\nbyte_map = 2, 0, 1\nbayer_pattern = grbg\nground_truth = "
                                "@DIR@/gt.png\nrate_hz = 50\ncount = 2\n"
                                "out.frames = t/frames\n" +
                                raw_chain(),
                            dir.path());
  stereo_test::LoggedSystem s(stereo_test::config(text));
  run_to_end(s);
  const cv::Mat disparity = cv::imread((dir / "out/disparity_000002.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(disparity.empty()) << s.log();
  const cv::Mat gt = cv::imread((dir / "gt.png").string(), cv::IMREAD_UNCHANGED);
  const stereo::Evaluation e = stereo::evaluate(disparity, gt, 256.0);
  // Demosaicing blurs the random dots a little: close, not exact.
  EXPECT_LT(e.bad2, 0.05) << "bad-2 " << e.bad2;
  EXPECT_GT(e.density, 0.7) << "density " << e.density;
  // The deinterleave stage ran: a time above zero (any size: under load it takes milliseconds).
  EXPECT_THAT(s.log(), testing::ContainsRegex("deinterleave (0\\.[0-9]*[1-9]|[1-9][0-9]*\\.[0-9]+)"));
}

// Raw frames as a Bumblebee-style camera records them: three gray sensors byte-interleaved in
// one 8-bit image per frame (the third repeats the left), saved as PNG files.
TEST(Pipeline, RecordedRawFramesThroughTheWholeChain) {
  TempDir dir;
  stereo::SyntheticSceneOptions o;
  o.size = {320, 240};
  o.background_disparity = 4;
  const auto scene = stereo::make_random_dot_scene(o);
  const std::vector<int> byte_map{2, 0, 1};  // byte i of a pixel group comes from camera byte_map[i]
  const std::vector<cv::Mat> sensors{scene.left, scene.right, scene.left};
  const cv::Mat raw = stereo::interleave(sensors, byte_map);
  ASSERT_EQ(raw.cols, 3 * 320);
  for (int i = 1; i <= 2; ++i) ASSERT_TRUE(cv::imwrite((dir / ("raw_" + std::to_string(i) + ".png")).string(), raw));
  cv::Mat gt(scene.disparity.size(), CV_16UC1, cv::Scalar(0));
  for (int y = 0; y < gt.rows; ++y) {
    for (int x = 0; x < gt.cols; ++x) {
      if (scene.visible.at<std::uint8_t>(y, x) != 0) {
        gt.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(scene.disparity.at<float>(y, x) * 256.0f + 0.5f);
      }
    }
  }
  const std::string text = stereo_test::with_dir(
      "[system]\nname = " + test_support::unique_name("recorded") +
          "\n[acquisition:cam]\nsource = raw\nraw_from = recorded\nraw_files = @DIR@/raw_*.png\ncameras = 3\n"
          "bayer_pattern = none\nrate_hz = 50\nout.frames = t/frames\n" +
          raw_chain(),
      dir.path());
  stereo_test::LoggedSystem s(stereo_test::config(text));
  run_to_end(s);
  EXPECT_THAT(s.log(), HasSubstr("recorded: 2 file(s)"));
  EXPECT_THAT(s.log(), HasSubstr("320x240 per camera"));
  const cv::Mat disparity = cv::imread((dir / "out/disparity_000002.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(disparity.empty()) << s.log();
  const stereo::Evaluation e = stereo::evaluate(disparity, gt, 256.0);
  EXPECT_LT(e.bad2, 0.02) << "bad-2 " << e.bad2;
  EXPECT_GT(e.density, 0.85) << "density " << e.density;
}

TEST(Pipeline, RectificationWithACalibrationFile) {
  TempDir dir;
  // An ideal, distortion-free pair: rectification maps (nearly) onto itself, so the scene
  // must still be recovered, through the remap stage.
  stereo::StereoCalibration::ideal({320, 240}, 400, 0.1).save(dir / "calib.yml");
  auto text = synthetic_system(dir, 2, 1);
  text.replace(text.find("num_disparities = 32"), 20, "num_disparities = 32\ncalibration = " + (dir / "calib.yml").string());
  stereo_test::LoggedSystem r(stereo_test::config(text));
  run_to_end(r);
  const cv::Mat disparity = cv::imread((dir / "out/disparity_000002.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(disparity.empty()) << r.log();
  const cv::Mat gt = cv::imread((dir / "gt.png").string(), cv::IMREAD_UNCHANGED);
  const stereo::Evaluation e = stereo::evaluate(disparity, gt, 256.0);
  EXPECT_LT(e.bad2, 0.05) << "bad-2 " << e.bad2;
  EXPECT_THAT(r.log(), testing::ContainsRegex("rectify [0-9]*\\.[0-9]*[1-9]"));
  EXPECT_THAT(r.log(), HasSubstr("calib.yml' for 320x240 images"));
}

TEST(Pipeline, SideBySideVideoFile) {
  TempDir dir;
  stereo::SyntheticSceneOptions o;
  o.size = {160, 120};
  const auto scene = stereo::make_random_dot_scene(o);
  cv::Mat both, bgr;
  cv::hconcat(scene.left, scene.right, both);
  cv::cvtColor(both, bgr, cv::COLOR_GRAY2BGR);
  const auto video = dir / "sbs.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, bgr.size());
    if (!writer.isOpened()) GTEST_SKIP() << "no MJPEG writer in this OpenCV";
    for (int i = 0; i < 3; ++i) writer.write(bgr);
  }
  const std::string text = stereo_test::with_dir(
      "[system]\nname = " + test_support::unique_name("video") +
          "\n[acquisition:cam]\nsource = video\nvideo = @DIR@/sbs.avi\nformat = gray\nrate_hz = "
          "50\nout.frames = t/frames\n"
          "[stereo:match]\nthreads = 1\nnum_disparities = 32\nin.frames = t/frames\nout.disparity = "
          "t/disparity\n"
          "[transfer:out]\noutput_dir = @DIR@/out\nwrite = kitti\nexpect = 3\nin.disparity = t/disparity\n"
          "out.results = t/results\n" +
          stereo_test::topics("1MiB", "1MiB"),
      dir.path());
  stereo_test::LoggedSystem s(stereo_test::config(text));
  run_to_end(s);
  const cv::Mat disparity = cv::imread((dir / "out/disparity_000003.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(disparity.size(), cv::Size(160, 120)) << s.log();
  EXPECT_THAT(s.log(), HasSubstr("side-by-side, 160x120 per camera"));
}

TEST(Pipeline, ShippedConfigsAreValid) {
  for (const char* name : {"stereo.ini", "stereo-replicated.ini", "stereo-raw.ini", "stereo-processes-acquisition.ini",
                           "stereo-processes-processing.ini", "stereo-ros2.ini"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(compage::load_system_config(std::filesystem::path(CONFIG_DIR) / name, stereo_test::registry()));
  }
}

TEST(Pipeline, AloeFromFilesWritesEveryOutput) {
  TempDir dir;
  const std::string data = OPENCV_DATA;
  const std::string text = stereo_test::with_dir(
      "[system]\nname = " + test_support::unique_name("aloe") + "\n[acquisition:cam]\nleft = " + data +
          "/aloeL.jpg\nright = " + data +
          "/aloeR.jpg\nformat = bgr\ncount = 1\nout.frames = t/frames\n"
          "[stereo:match]\nnum_disparities = 224\nin.frames = t/frames\nout.disparity = t/disparity\n"
          "[transfer:out]\noutput_dir = @DIR@/out\nevery = 0\nexpect = 1\nin.disparity = "
          "t/disparity\nout.results = t/results\n" +
          stereo_test::topics("9MiB", "5MiB"),
      dir.path());
  stereo_test::LoggedSystem s(stereo_test::config(text));
  run_to_end(s);
  const cv::Mat disparity = cv::imread((dir / "out/disparity_000001.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(disparity.size(), cv::Size(1282, 1110)) << s.log();
  const cv::Mat gt = cv::imread(data + "/aloeGT.png", cv::IMREAD_UNCHANGED);
  const stereo::Evaluation e = stereo::evaluate(disparity, gt, 1.0);
  EXPECT_LT(e.bad2_with_invalid, 0.35) << e.bad2_with_invalid;  // SGBM-3WAY: 0.30
  std::ifstream ply(dir / "out/cloud_000001.ply");
  std::string magic;
  ply >> magic;
  EXPECT_EQ(magic, "ply");
}

}  // namespace
