// The tools: compage-calibrate on the opencv-doc chessboard pairs (RMS < 1 px, a file the
// stereo stage loads), stereo-eval figures and errors.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "pipeline_support.hpp"
#include "stereo/stereo_calibration.hpp"
#include "stereo/synthetic_scene.hpp"

namespace {

using stereo_test::TempDir;
using testing::HasSubstr;

double number_after(const std::string& text, const std::string& label) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(label + "\\s*([0-9.]+)"))) return -1;
  return std::stod(m[1]);
}

TEST(Calibrate, ChessboardPairsGiveSubpixelRmsAndALoadableFile) {
  TempDir dir;
  const auto file = dir / "calib.yml";
  const auto [rc, out] = stereo_test::run(std::string(CALIBRATE_TOOL) + " -o " + stereo_test::quoted(file));
  ASSERT_EQ(rc, 0) << out;
  const double rms = number_after(out, "RMS reprojection error:");
  EXPECT_GT(rms, 0) << out;
  EXPECT_LT(rms, 1.0) << out;
  EXPECT_LT(number_after(out, "rectified row error: mean"), 0.5) << out;
  const auto c = stereo::StereoCalibration::load(file);
  EXPECT_EQ(c.image_size, cv::Size(640, 480));
  EXPECT_NEAR(c.rms, rms, 1e-3);
  EXPECT_FALSE(c.Q.empty());
}

TEST(Calibrate, NoImagesIsAClearError) {
  const auto [rc, out] = stereo_test::run(std::string(CALIBRATE_TOOL) + " --left '/nonexistent/l*.png' -o /dev/null");
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(out, HasSubstr("/nonexistent/l*.png"));
}

TEST(Eval, PerfectDisparityScoresZeroAndWritesColours) {
  TempDir dir;
  const auto scene = stereo::make_random_dot_scene({});
  cv::Mat gt;
  scene.disparity.convertTo(gt, CV_16U, 256.0);
  cv::imwrite((dir / "gt.png").string(), gt);
  const auto [rc, out] = stereo_test::run(std::string(EVAL_TOOL) + " " + stereo_test::quoted(dir / "gt.png") + " " +
                                          stereo_test::quoted(dir / "gt.png") + " --gt-scale 256 --color " +
                                          stereo_test::quoted(dir / "c.png") + " --gt-color " +
                                          stereo_test::quoted(dir / "g.png"));
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(number_after(out, "bad-2 \\(valid\\):"), 0.0) << out;
  EXPECT_EQ(number_after(out, "density:"), 100.0) << out;
  EXPECT_TRUE(std::filesystem::exists(dir / "c.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "g.png"));
}

TEST(Eval, SizeMismatchAndMissingFilesAreClearErrors) {
  TempDir dir;
  cv::imwrite((dir / "a.png").string(), cv::Mat(10, 20, CV_16UC1, cv::Scalar(256)));
  cv::imwrite((dir / "b.png").string(), cv::Mat(10, 30, CV_8UC1, cv::Scalar(1)));
  auto [rc, out] = stereo_test::run(std::string(EVAL_TOOL) + " " + stereo_test::quoted(dir / "a.png") + " " +
                                    stereo_test::quoted(dir / "b.png"));
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(out, HasSubstr("20x10"));
  EXPECT_THAT(out, HasSubstr("30x10"));
  std::tie(rc, out) = stereo_test::run(std::string(EVAL_TOOL) + " /nonexistent.png " + stereo_test::quoted(dir / "b.png"));
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(out, HasSubstr("/nonexistent.png"));
}

}  // namespace
