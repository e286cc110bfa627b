#include "stereo/stereo_calibration.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <unistd.h>

#include <opencv2/calib3d.hpp>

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

// Same shape, type and values (within what the file's decimal text keeps).
void expect_same(const char* key, const cv::Mat& back, const cv::Mat& written) {
  ASSERT_FALSE(written.empty()) << key;
  EXPECT_EQ(back.rows, written.rows) << key;
  EXPECT_EQ(back.cols, written.cols) << key;
  EXPECT_EQ(back.type(), written.type()) << key;
  if (back.size() == written.size() && back.type() == written.type()) {
    EXPECT_LT(cv::norm(back, written, cv::NORM_INF), 1e-9) << key << ":\n"
                                                           << back << "\nwritten:\n"
                                                           << written;
  }
}

// A pair where nothing is alike (two intrinsics, two distortion models of different lengths, a
// rotation, a baseline with all three components) and a rectification that load() would not
// compute itself (alpha 1, load() uses 0): every field the file holds comes back as written.
TEST_F(CalibrationFile, RoundTripsThroughYamlAndXml) {
  StereoCalibration c;
  c.image_size = {640, 480};
  c.K1 = (cv::Mat_<double>(3, 3) << 512.5, 0.25, 321.75, 0, 509.125, 238.5, 0, 0, 1);
  c.K2 = (cv::Mat_<double>(3, 3) << 498.0625, 0, 318.375, 0, 501.5, 243.25, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.125, 0.0625, 0.001, -0.002, 0.0078125);
  c.D2 = (cv::Mat_<double>(1, 8) << 0.09375, -0.03125, -0.0015, 0.0025, 0.00390625, 0.0125, -0.006, 0.0005);
  const cv::Mat rotation = (cv::Mat_<double>(3, 1) << 0.01, -0.02, 0.005);
  cv::Rodrigues(rotation, c.R);
  c.T = (cv::Mat_<double>(3, 1) << -0.12, 0.004, -0.0025);
  c.rectify(1.0);
  c.rms = 0.25;
  StereoCalibration recomputed = c;  // cv::Mat copies share data: new outputs, not c's
  recomputed.R1 = recomputed.R2 = recomputed.P1 = recomputed.P2 = recomputed.Q = cv::Mat();
  recomputed.rectify(0.0);
  ASSERT_GT(cv::norm(recomputed.P1, c.P1, cv::NORM_INF), 1e-3)
      << "alpha must make a difference for this check";
  ASSERT_GT(cv::norm(c.K1, c.K2, cv::NORM_INF), 1.0);
  for (const char* name : {"calib.yml", "calib.xml"}) {
    SCOPED_TRACE(name);
    c.save(dir_ / name);
    const StereoCalibration back = StereoCalibration::load(dir_ / name);
    EXPECT_EQ(back.image_size, c.image_size);
    expect_same("K1", back.K1, c.K1);
    expect_same("D1", back.D1, c.D1);
    expect_same("K2", back.K2, c.K2);
    expect_same("D2", back.D2, c.D2);
    expect_same("R", back.R, c.R);
    expect_same("T", back.T, c.T);
    expect_same("R1", back.R1, c.R1);
    expect_same("R2", back.R2, c.R2);
    expect_same("P1", back.P1, c.P1);
    expect_same("P2", back.P2, c.P2);
    expect_same("Q", back.Q, c.Q);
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
