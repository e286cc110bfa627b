#include "stereo/stereo_calibration.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <unistd.h>

#include "stereo/error.hpp"
#include "stereo/rectifier.hpp"

namespace stereo {
namespace {

class CalibrationFile : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("stereo_calibration_test_" + std::to_string(::getpid()) + "_" +
            testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST_F(CalibrationFile, RoundTripsThroughYamlAndXml) {
  StereoCalibration c = StereoCalibration::ideal({640, 480}, 500, 0.12);
  c.rms = 0.25;
  for (const char* name : {"calib.yml", "calib.xml"}) {
    c.save(dir_ / name);
    const StereoCalibration back = StereoCalibration::load(dir_ / name);
    EXPECT_EQ(back.image_size, c.image_size);
    EXPECT_LT(cv::norm(back.K1, c.K1), 1e-9);
    EXPECT_LT(cv::norm(back.T, c.T), 1e-9);
    EXPECT_LT(cv::norm(back.Q, c.Q), 1e-9);
    EXPECT_DOUBLE_EQ(back.rms, 0.25);
    EXPECT_EQ(back.source, (dir_ / name).string());
  }
}

TEST_F(CalibrationFile, ForAnotherResolutionIsRefusedNamingTheFileAndBothSizes) {
  const auto path = dir_ / "calib.yml";
  StereoCalibration::ideal({640, 480}, 500, 0.12).save(path);
  const std::string m = message_of([&] { StereoCalibration::load(path, {1282, 1110}); });
  EXPECT_NE(m.find(path.string()), std::string::npos) << m;
  EXPECT_NE(m.find("640x480"), std::string::npos) << m;
  EXPECT_NE(m.find("1282x1110"), std::string::npos) << m;
  // The rectifier says the same when handed images of another size.
  const Rectifier rect(StereoCalibration::load(path), 1);
  const std::string m2 = message_of([&] { rect.check_size({1282, 1110}); });
  EXPECT_NE(m2.find(path.string()), std::string::npos) << m2;
  EXPECT_NE(m2.find("1282x1110"), std::string::npos) << m2;
}

TEST_F(CalibrationFile, MissingCorruptOrIncompleteFilesGiveClearErrors) {
  EXPECT_NE(message_of([&] { StereoCalibration::load(dir_ / "none.yml"); }).find("none.yml"), std::string::npos);
  const auto corrupt = dir_ / "corrupt.yml";
  std::ofstream(corrupt) << "%YAML:1.0\nK1: [ this is : not yaml\n";
  EXPECT_NE(message_of([&] { StereoCalibration::load(corrupt); }).find("corrupt.yml"), std::string::npos);
  const auto partial = dir_ / "partial.yml";
  {
    cv::FileStorage fs(partial.string(), cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480 << "K1" << cv::Mat::eye(3, 3, CV_64F);
  }
  const std::string m = message_of([&] { StereoCalibration::load(partial); });
  EXPECT_NE(m.find("D1"), std::string::npos) << m;
}

}  // namespace
}  // namespace stereo
