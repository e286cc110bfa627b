// stereo-eval: Middlebury-style figures of a disparity map (KITTI 16-bit PNG) against a
// ground truth image, and optional colour images of both on the same scale.

#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "disparity_image.hpp"
#include "stereo/evaluation.hpp"
#include "stereo/matcher.hpp"

namespace {

cv::Mat read(const std::string& file, const char* what) {
  cv::Mat m = cv::imread(file, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw std::runtime_error(std::string(what) + " '" + file + "': cannot read it as an image");
  if (m.channels() != 1) throw std::runtime_error(std::string(what) + " '" + file + "': expected one channel");
  return m;
}

cv::Mat small(const cv::Mat& m, int max_width) {
  if (max_width <= 0 || m.cols <= max_width) return m;
  cv::Mat out;
  const double f = static_cast<double>(max_width) / m.cols;
  cv::resize(m, out, {}, f, f, cv::INTER_AREA);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stereo-eval: bad-1, bad-2, density of a disparity map against ground truth"};
  std::string disparity_file, gt_file, color_out, gt_color_out;
  double gt_scale = 1.0, max_d = 0;
  int max_width = 0;
  app.add_option("disparity", disparity_file, "disparity map: 16-bit PNG, value = d x 256, 0 = invalid (KITTI)")->required();
  app.add_option("ground_truth", gt_file, "ground truth: value = d x scale, 0 = unknown (Middlebury aloeGT.png: scale 1)")->required();
  app.add_option("--gt-scale", gt_scale, "ground-truth value per pixel of disparity")->check(CLI::PositiveNumber);
  app.add_option("--color", color_out, "write the colour-mapped disparity here");
  app.add_option("--gt-color", gt_color_out, "write the colour-mapped ground truth here (same scale)");
  app.add_option("--max-disparity", max_d, "top of the colour scale (default: the ground truth's maximum)");
  app.add_option("--max-width", max_width, "downscale the colour images to this width (0 = keep)");
  CLI11_PARSE(app, argc, argv);
  try {
    const cv::Mat disparity = read(disparity_file, "disparity");
    if (disparity.type() != CV_16UC1) throw std::runtime_error("disparity '" + disparity_file + "': expected a 16-bit PNG (KITTI)");
    const cv::Mat gt = read(gt_file, "ground truth");
    if (gt.size() != disparity.size()) {
      throw std::runtime_error("disparity '" + disparity_file + "' is " + std::to_string(disparity.cols) + "x" +
                               std::to_string(disparity.rows) + " but ground truth '" + gt_file + "' is " +
                               std::to_string(gt.cols) + "x" + std::to_string(gt.rows));
    }
    const stereo::Evaluation e = stereo::evaluate(disparity, gt, gt_scale);
    std::printf("disparity:          %s\nground truth:       %s (%zu known pixels)\n", disparity_file.c_str(), gt_file.c_str(),
                e.ground_truth_pixels);
    std::printf("density:            %6.2f %%\n", 100 * e.density);
    std::printf("bad-1 (valid):      %6.2f %%\n", 100 * e.bad1);
    std::printf("bad-2 (valid):      %6.2f %%\n", 100 * e.bad2);
    std::printf("bad-2 (invalid=bad): %5.2f %%\n", 100 * e.bad2_with_invalid);
    if (!color_out.empty() || !gt_color_out.empty()) {
      cv::Mat gt_pixels;
      gt.convertTo(gt_pixels, CV_32F, 1.0 / gt_scale);
      double lo = 0, hi = 0;
      cv::minMaxLoc(gt_pixels, &lo, &hi);
      const double top = max_d > 0 ? max_d : hi;
      if (!color_out.empty()) stereo::pipeline::write_image(color_out, small(stereo::pipeline::colorize_disparity(disparity, 0, top), max_width));
      if (!gt_color_out.empty()) stereo::pipeline::write_image(gt_color_out, small(stereo::pipeline::colorize_disparity(gt_pixels, 0, top), max_width));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stereo-eval: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
