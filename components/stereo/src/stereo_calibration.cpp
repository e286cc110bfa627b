#include "stereo/stereo_calibration.hpp"

#include <opencv2/calib3d.hpp>

#include "stereo/error.hpp"

namespace stereo {
namespace {

std::string size_text(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

cv::Mat read_matrix(const cv::FileStorage& fs, const std::string& file, const char* key, bool required) {
  cv::Mat m;
  const cv::FileNode node = fs[key];
  if (node.empty()) {
    if (required) throw Error("calibration file '" + file + "': missing key '" + key + "'");
    return m;
  }
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    throw Error("calibration file '" + file + "': key '" + key + "' is not a matrix (" + e.msg + ")");
  }
  m.convertTo(m, CV_64F);
  return m;
}

void expect_shape(const cv::Mat& m, const std::string& file, const char* key, int rows, int cols) {
  if (m.rows * m.cols != rows * cols || (rows > 1 && cols > 1 && (m.rows != rows || m.cols != cols))) {
    throw Error("calibration file '" + file + "': key '" + key + "' must be " + std::to_string(rows) + "x" +
                std::to_string(cols) + ", got " + std::to_string(m.rows) + "x" + std::to_string(m.cols));
  }
}

}  // namespace

void StereoCalibration::rectify(double alpha) {
  cv::stereoRectify(K1, D1, K2, D2, image_size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, alpha, image_size);
}

StereoCalibration StereoCalibration::load(const std::filesystem::path& path) {
  const std::string file = path.string();
  cv::FileStorage fs;
  try {
    if (!fs.open(file, cv::FileStorage::READ)) throw Error("calibration file '" + file + "': cannot open it");
  } catch (const cv::Exception& e) {
    throw Error("calibration file '" + file + "': cannot parse it (" + e.msg + ")");
  }
  StereoCalibration c;
  c.source = file;
  const cv::FileNode wn = fs["image_width"], hn = fs["image_height"];
  if (wn.empty() || hn.empty()) throw Error("calibration file '" + file + "': missing key 'image_width' or 'image_height'");
  c.image_size = {static_cast<int>(wn), static_cast<int>(hn)};
  if (c.image_size.width <= 0 || c.image_size.height <= 0) {
    throw Error("calibration file '" + file + "': bad image size " + size_text(c.image_size));
  }
  c.K1 = read_matrix(fs, file, "K1", true);
  c.D1 = read_matrix(fs, file, "D1", true);
  c.K2 = read_matrix(fs, file, "K2", true);
  c.D2 = read_matrix(fs, file, "D2", true);
  c.R = read_matrix(fs, file, "R", true);
  c.T = read_matrix(fs, file, "T", true);
  expect_shape(c.K1, file, "K1", 3, 3);
  expect_shape(c.K2, file, "K2", 3, 3);
  expect_shape(c.R, file, "R", 3, 3);
  expect_shape(c.T, file, "T", 3, 1);
  c.R1 = read_matrix(fs, file, "R1", false);
  c.R2 = read_matrix(fs, file, "R2", false);
  c.P1 = read_matrix(fs, file, "P1", false);
  c.P2 = read_matrix(fs, file, "P2", false);
  c.Q = read_matrix(fs, file, "Q", false);
  if (!fs["rms"].empty()) c.rms = static_cast<double>(fs["rms"]);
  if (c.R1.empty() || c.R2.empty() || c.P1.empty() || c.P2.empty() || c.Q.empty()) c.rectify();
  return c;
}

StereoCalibration StereoCalibration::load(const std::filesystem::path& path, cv::Size expected) {
  StereoCalibration c = load(path);
  if (c.image_size != expected) {
    throw Error("calibration file '" + path.string() + "' is for " + size_text(c.image_size) + " images, but the images are " +
                size_text(expected));
  }
  return c;
}

void StereoCalibration::save(const std::filesystem::path& path) const {
  StereoCalibration c = *this;
  if (c.R1.empty() || c.P1.empty() || c.Q.empty()) c.rectify();
  cv::FileStorage fs;
  try {
    if (!fs.open(path.string(), cv::FileStorage::WRITE)) throw Error("calibration file '" + path.string() + "': cannot write it");
    fs << "image_width" << c.image_size.width << "image_height" << c.image_size.height;
    fs << "K1" << c.K1 << "D1" << c.D1 << "K2" << c.K2 << "D2" << c.D2 << "R" << c.R << "T" << c.T;
    fs << "R1" << c.R1 << "R2" << c.R2 << "P1" << c.P1 << "P2" << c.P2 << "Q" << c.Q;
    if (c.rms >= 0) fs << "rms" << c.rms;
  } catch (const cv::Exception& e) {
    throw Error("calibration file '" + path.string() + "': cannot write it (" + e.msg + ")");
  }
}

StereoCalibration StereoCalibration::ideal(cv::Size size, double focal_px, double baseline) {
  StereoCalibration c;
  c.image_size = size;
  c.K1 = (cv::Mat_<double>(3, 3) << focal_px, 0, (size.width - 1) / 2.0, 0, focal_px, (size.height - 1) / 2.0, 0, 0, 1);
  c.K2 = c.K1.clone();
  c.D1 = cv::Mat::zeros(1, 5, CV_64F);
  c.D2 = cv::Mat::zeros(1, 5, CV_64F);
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -baseline, 0, 0);
  c.rectify();
  return c;
}

}  // namespace stereo
