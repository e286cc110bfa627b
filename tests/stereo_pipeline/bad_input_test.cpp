// Bad input: missing and corrupt image files, mismatched left/right sizes, a calibration for
// another resolution, out-of-range parameters. Clear errors naming the culprit, no crash;
// the system keeps running or stops as configured.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "compage/error.hpp"
#include "pipeline_support.hpp"
#include "stereo/stereo_calibration.hpp"
#include "stereo/synthetic_scene.hpp"

namespace {

using namespace std::chrono_literals;
using stereo_test::TempDir;
using testing::HasSubstr;

class BadInput : public testing::Test {
 protected:
  TempDir dir;

  void SetUp() override {
    stereo::SyntheticSceneOptions o;
    o.size = {160, 120};
    const auto scene = stereo::make_random_dot_scene(o);
    cv::imwrite((dir / "l1.png").string(), scene.left);
    cv::imwrite((dir / "r1.png").string(), scene.right);
    cv::imwrite((dir / "l3.png").string(), scene.left);
    cv::imwrite((dir / "r3.png").string(), scene.right);
    cv::imwrite((dir / "narrow.png").string(), scene.right.colRange(0, 150));
    dir.write("corrupt.png", "\x89PNG\r\n\x1a\n this is not really a PNG file");
  }

  /// A pipeline reading `left`/`right` (comma lists) with the given extra keys.
  std::string files_system(const std::string& left, const std::string& right, const std::string& acquisition = "",
                           const std::string& stereo = "", const std::string& system = "") const {
    return stereo_test::with_dir(
        "[system]\nname = " + test_support::unique_name("bad") + "\n" + system +
            "[acquisition:cam]\nformat = gray\nrate_hz = 50\nleft = " + left + "\nright = " + right + "\n" +
            acquisition +
            "out.frames = t/frames\n"
            "[stereo:match]\nthreads = 1\nnum_disparities = 16\n" +
            stereo +
            "in.frames = t/frames\nout.disparity = t/disparity\n"
            "[transfer:out]\noutput_dir = @DIR@/out\nwrite = kitti\nin.disparity = t/disparity\n"
            "out.results = t/results\n" +
            stereo_test::topics("1MiB", "1MiB"),
        dir.path());
  }

  /// The message of what start() throws, or "" if it starts.
  static std::string start_error(const std::string& text) {
    stereo_test::LoggedSystem s(stereo_test::config(text));
    try {
      s.system->start();
    } catch (const compage::Error& e) {
      return e.what();
    }
    s.system->stop();
    return "";
  }
};

TEST_F(BadInput, MissingImageFileFailsInitialisationNamingIt) {
  const auto error = start_error(files_system("@DIR@/l1.png", "@DIR@/nowhere.png"));
  EXPECT_THAT(error, HasSubstr("nowhere.png"));
  EXPECT_THAT(error, HasSubstr("no such file"));
}

TEST_F(BadInput, RecordedRawFramesThatAreNotRawAreRefusedNamingTheFile) {
  const auto raw_system = [&](const std::string& files) {
    return stereo_test::with_dir(
        "[system]\nname = " + test_support::unique_name("badraw") +
            "\n[acquisition:cam]\nsource = raw\nraw_from = recorded\nraw_files = " + files +
            "\ncameras = 3\nbayer_pattern = none\nrate_hz = 50\nout.frames = t/frames\n"
            "[stereo:match]\nbyte_map = 2, 0, 1\nthreads = 1\nnum_disparities = 16\nin.frames = t/frames\n"
            "out.disparity = t/disparity\n"
            "[transfer:out]\noutput_dir = @DIR@/out\nwrite = kitti\nin.disparity = t/disparity\n"
            "out.results = t/results\n" +
            stereo_test::topics("1MiB", "1MiB"),
        dir.path());
  };
  cv::imwrite((dir / "colour.png").string(), cv::Mat(120, 480, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((dir / "odd.png").string(), cv::Mat(120, 481, CV_8UC1, cv::Scalar(7)));
  EXPECT_THAT(start_error(raw_system("@DIR@/colour.png")), HasSubstr("colour.png: a raw frame is one 8-bit channel"));
  EXPECT_THAT(start_error(raw_system("@DIR@/odd.png")), HasSubstr("odd.png: a raw frame 481 bytes wide cannot hold 3"));
  EXPECT_THAT(start_error(raw_system("@DIR@/corrupt.png")), HasSubstr("corrupt.png: not a readable image"));
  EXPECT_THAT(start_error(raw_system("@DIR@/gone.png")), HasSubstr("gone.png: raw frame file not found"));
}

TEST_F(BadInput, GlobMatchingNothingIsAnError) {
  EXPECT_THAT(start_error(files_system("@DIR@/zz*.png", "@DIR@/r1.png")), HasSubstr("matches no file"));
}

TEST_F(BadInput, CorruptFirstImageFailsInitialisationNamingIt) {
  const auto error = start_error(files_system("@DIR@/corrupt.png", "@DIR@/r1.png"));
  EXPECT_THAT(error, HasSubstr("corrupt.png"));
}

TEST_F(BadInput, MismatchedLeftRightSizesAreRefused) {
  const auto error = start_error(files_system("@DIR@/l1.png", "@DIR@/narrow.png"));
  EXPECT_THAT(error, HasSubstr("160x120"));
  EXPECT_THAT(error, HasSubstr("150x120"));
  EXPECT_THAT(error, HasSubstr("sizes differ"));
}

TEST_F(BadInput, LeftAndRightListsOfDifferentLengthsAreRefused) {
  EXPECT_THAT(start_error(files_system("@DIR@/l1.png, @DIR@/l3.png", "@DIR@/r1.png")), HasSubstr("2 left images but 1 right"));
}

TEST_F(BadInput, CorruptImageDuringTheRunIsSkippedAndTheSystemGoesOn) {
  stereo_test::LoggedSystem s(stereo_test::config(
      files_system("@DIR@/l1.png, @DIR@/corrupt.png, @DIR@/l3.png", "@DIR@/r1.png, @DIR@/r1.png, @DIR@/r3.png", "",
                   "", "duration = 3s\n")));
  s.system->start();
  ASSERT_TRUE(s.system->wait_for(60s));
  EXPECT_TRUE(s.system->stop().clean()) << s.log();
  EXPECT_THAT(s.log(), HasSubstr("skipping a frame: image file"));
  EXPECT_THAT(s.log(), HasSubstr("corrupt.png"));
  EXPECT_THAT(s.log(), HasSubstr("2 frame(s) delivered"));
}

TEST_F(BadInput, CorruptImageDuringTheRunStopsTheSystemWhenConfigured) {
  stereo_test::LoggedSystem s(stereo_test::config(
      files_system("@DIR@/l1.png, @DIR@/corrupt.png", "@DIR@/r1.png, @DIR@/r1.png", "on_error = stop\n", "",
                   "duration = 30s\n")));
  s.system->start();
  ASSERT_TRUE(s.system->wait_for(60s));
  const auto report = s.system->stop();
  ASSERT_EQ(report.failed.size(), 1u) << s.log();
  EXPECT_EQ(report.failed[0], "cam");
  EXPECT_THAT(s.system->status("cam").error, HasSubstr("corrupt.png"));
}

TEST_F(BadInput, CalibrationForAnotherResolutionIsRefused) {
  const auto calibration = dir / "calib.yml";
  stereo::StereoCalibration::ideal({640, 480}, 500, 0.1).save(calibration);
  stereo_test::LoggedSystem s(stereo_test::config(files_system(
      "@DIR@/l1.png", "@DIR@/r1.png", "loop = true\n", "calibration = " + calibration.string() + "\n", "duration = 30s\n")));
  s.system->start();
  ASSERT_TRUE(s.system->wait_for(60s));
  const auto report = s.system->stop();
  ASSERT_EQ(report.failed.size(), 1u) << s.log();
  EXPECT_EQ(report.failed[0], "match");
  const std::string error = s.system->status("match").error;
  EXPECT_THAT(error, HasSubstr("calib.yml"));
  EXPECT_THAT(error, HasSubstr("640x480"));
  EXPECT_THAT(error, HasSubstr("160x120"));
}

TEST_F(BadInput, MissingCalibrationFileFailsInitialisation) {
  EXPECT_THAT(start_error(files_system("@DIR@/l1.png", "@DIR@/r1.png", "", "calibration = @DIR@/none.yml\n")),
              HasSubstr("none.yml"));
}

TEST_F(BadInput, NumDisparitiesOutOfRangeIsAConfigurationError) {
  std::string text = files_system("@DIR@/l1.png", "@DIR@/r1.png");
  text.replace(text.find("num_disparities = 16"), 20, "num_disparities = 300");
  try {
    (void)stereo_test::config(text);
    FAIL() << "accepted num_disparities = 300";
  } catch (const compage::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("num_disparities"));
    EXPECT_THAT(e.what(), HasSubstr("256"));
  }
}

TEST_F(BadInput, NumDisparitiesNotAMultipleOf16FailsInitialisation) {
  std::string text = files_system("@DIR@/l1.png", "@DIR@/r1.png");
  text.replace(text.find("num_disparities = 16"), 20, "num_disparities = 100");
  EXPECT_THAT(start_error(text), HasSubstr("num_disparities"));
}

TEST_F(BadInput, FramesLargerThanTheTopicAreRefusedAtInitialisation) {
  std::string text = files_system("@DIR@/l1.png", "@DIR@/r1.png");
  text.replace(text.find("max_payload = 1MiB"), 18, "max_payload = 1000");
  EXPECT_THAT(start_error(text), HasSubstr("max_payload"));
}

}  // namespace
