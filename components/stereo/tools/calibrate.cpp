// compage-calibrate: OpenCV stereo calibration on chessboard pairs -> the calibration file
// the stereo component reads (stereo::StereoCalibration's format), with the RMS
// reprojection error and the rectification quality printed.

#include <glob.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo/stereo_calibration.hpp"

namespace {

constexpr const char* kData = "/usr/share/doc/opencv-doc/examples/data";

std::vector<std::string> expand(const std::string& pattern) {
  glob_t g{};
  std::vector<std::string> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0) {
    for (std::size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  }
  ::globfree(&g);
  if (out.empty()) throw std::runtime_error("'" + pattern + "' matches no file");
  return out;
}

bool find_corners(const cv::Mat& gray, cv::Size board, std::vector<cv::Point2f>& corners) {
  if (!cv::findChessboardCorners(gray, board, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return false;
  }
  cv::cornerSubPix(gray, corners, {11, 11}, {-1, -1},
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"compage-calibrate: stereo calibration from chessboard image pairs"};
  std::string left_pattern = std::string(kData) + "/left[0-9][0-9].jpg";
  std::string right_pattern = std::string(kData) + "/right[0-9][0-9].jpg";
  std::string output = "stereo_calibration.yml";
  int cols = 9, rows = 6;
  double square = 1.0, alpha = 0.0;
  app.add_option("--left", left_pattern, "left images (glob pattern, sorted)")->capture_default_str();
  app.add_option("--right", right_pattern, "right images (glob pattern, sorted like the left ones)")->capture_default_str();
  app.add_option("--cols", cols, "inner corners per chessboard row")->capture_default_str()->check(CLI::Range(2, 100));
  app.add_option("--rows", rows, "inner corners per chessboard column")->capture_default_str()->check(CLI::Range(2, 100));
  app.add_option("--square", square, "side of a chessboard square (unit of the baseline)")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--alpha", alpha, "rectification: 0 = valid pixels only, 1 = keep all")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  app.add_option("-o,--output", output, "calibration file to write (.yml, .yaml or .xml)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    const auto lefts = expand(left_pattern), rights = expand(right_pattern);
    if (lefts.size() != rights.size()) {
      throw std::runtime_error(std::to_string(lefts.size()) + " left images but " + std::to_string(rights.size()) + " right images");
    }
    const cv::Size board(cols, rows);
    std::vector<cv::Point3f> object;
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x) object.emplace_back(static_cast<float>(x * square), static_cast<float>(y * square), 0.0f);

    std::vector<std::vector<cv::Point2f>> pts1, pts2;
    std::vector<std::vector<cv::Point3f>> objects;
    cv::Size size;
    for (std::size_t i = 0; i < lefts.size(); ++i) {
      const cv::Mat l = cv::imread(lefts[i], cv::IMREAD_GRAYSCALE), r = cv::imread(rights[i], cv::IMREAD_GRAYSCALE);
      if (l.empty()) throw std::runtime_error("image '" + lefts[i] + "': cannot read it");
      if (r.empty()) throw std::runtime_error("image '" + rights[i] + "': cannot read it");
      if (l.size() != r.size() || (!size.empty() && l.size() != size)) {
        throw std::runtime_error("image '" + rights[i] + "': size differs from the other images");
      }
      size = l.size();
      std::vector<cv::Point2f> c1, c2;
      if (!find_corners(l, board, c1) || !find_corners(r, board, c2)) {
        std::printf("skipped %s / %s: chessboard not found in both\n", lefts[i].c_str(), rights[i].c_str());
        continue;
      }
      pts1.push_back(c1);
      pts2.push_back(c2);
      objects.push_back(object);
    }
    if (objects.size() < 3) throw std::runtime_error("only " + std::to_string(objects.size()) + " usable pairs (3 needed)");
    std::printf("%zu of %zu pairs usable, images %dx%d, board %dx%d\n", objects.size(), lefts.size(), size.width, size.height,
                cols, rows);

    stereo::StereoCalibration c;
    c.image_size = size;
    // Each camera alone first: a good start for the joint optimisation.
    std::vector<cv::Mat> rv, tv;
    const double rms1 = cv::calibrateCamera(objects, pts1, size, c.K1, c.D1, rv, tv);
    const double rms2 = cv::calibrateCamera(objects, pts2, size, c.K2, c.D2, rv, tv);
    cv::Mat E, F;
    c.rms = cv::stereoCalibrate(objects, pts1, pts2, c.K1, c.D1, c.K2, c.D2, size, c.R, c.T, E, F,
                                cv::CALIB_USE_INTRINSIC_GUESS,
                                cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-6));
    c.rectify(alpha);

    // Rectification quality: after rectification a corner has the same row in both images.
    double sum = 0, worst = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      std::vector<cv::Point2f> r1, r2;
      cv::undistortPoints(pts1[i], r1, c.K1, c.D1, c.R1, c.P1);
      cv::undistortPoints(pts2[i], r2, c.K2, c.D2, c.R2, c.P2);
      for (std::size_t k = 0; k < r1.size(); ++k) {
        const double dy = std::abs(r1[k].y - r2[k].y);
        sum += dy;
        worst = std::max(worst, dy);
        ++n;
      }
    }
    c.save(output);
    std::printf("per camera RMS: left %.4f px, right %.4f px\n", rms1, rms2);
    std::printf("RMS reprojection error: %.4f px\n", c.rms);
    std::printf("rectified row error: mean %.4f px, max %.4f px (%zu corners)\n", sum / static_cast<double>(n), worst, n);
    std::printf("baseline: %.4f (square units), focal %.1f px\n", cv::norm(c.T), c.P1.at<double>(0, 0));
    std::printf("wrote %s\n", output.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compage-calibrate: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
