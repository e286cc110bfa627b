// SyntheticSource: stereo_core's random-dot scene, the same exactly known pair every frame.

#include <opencv2/imgcodecs.hpp>

#include "pair_source.hpp"
#include "pair_writer.hpp"
#include "stereo/error.hpp"
#include "stereo/synthetic_scene.hpp"

namespace stereo::pipeline {
namespace {

/// @brief Rendered once at construction; each frame converts it into the payload.
/// @note Not thread-safe (one acquisition thread).
class SyntheticSource final : public PairSource {
 public:
  SyntheticSource(const SyntheticOptions& options, PairFormat format, BayerPattern pattern)
      : options_(options), format_(format), pattern_(pattern) {
    if (options.max_disparity < options.min_disparity) {
      throw Error("synthetic scene: max_disparity " + std::to_string(options.max_disparity) + " is below min_disparity " +
                  std::to_string(options.min_disparity));
    }
    SyntheticSceneOptions scene;
    scene.size = {options.width, options.height};
    scene.background_disparity = options.min_disparity;
    scene.seed = options.seed;
    // Three planes like the library's default scene, their disparities spread over the range.
    const int span = options.max_disparity - options.min_disparity;
    auto rect = [&](double x, double y, double w, double h) {
      return cv::Rect(static_cast<int>(x * options.width), static_cast<int>(y * options.height),
                      static_cast<int>(w * options.width), static_cast<int>(h * options.height));
    };
    scene.planes = {{rect(0.15, 0.15, 0.30, 0.35), options.min_disparity + span / 3},
                    {rect(0.50, 0.45, 0.35, 0.40), options.min_disparity + 2 * span / 3},
                    {rect(0.35, 0.30, 0.20, 0.30), options.max_disparity}};
    scene_ = make_random_dot_scene(scene);
    geometry_ = pair_geometry(scene.size, format_, pattern_);
    if (!options.ground_truth.empty()) write_ground_truth(options.ground_truth);
  }

  const FrameGeometry& geometry() const override { return geometry_; }
  std::string describe() const override {
    return "synthetic random-dot scene " + std::to_string(options_.width) + "x" + std::to_string(options_.height) +
           ", disparities " + std::to_string(options_.min_disparity) + ".." + std::to_string(options_.max_disparity);
  }

  bool fill(std::span<std::byte> payload) override {
    const std::size_t half = payload.size() / 2;
    write_image(scene_.left, format_, pattern_, payload.first(half));
    write_image(scene_.right, format_, pattern_, payload.subspan(half, half));
    return true;
  }

 private:
  /// KITTI 16-bit PNG of the exact disparity, 0 where the right camera does not see the pixel.
  void write_ground_truth(const std::filesystem::path& file) const {
    cv::Mat gt;
    scene_.disparity.convertTo(gt, CV_16U, 256.0);
    gt.setTo(0, scene_.visible == 0);
    if (!file.parent_path().empty()) std::filesystem::create_directories(file.parent_path());
    if (!cv::imwrite(file.string(), gt)) throw Error("ground truth '" + file.string() + "': cannot write it");
  }

  SyntheticOptions options_;
  PairFormat format_;
  BayerPattern pattern_;
  SyntheticScene scene_;
  FrameGeometry geometry_;
};

}  // namespace

std::unique_ptr<PairSource> make_synthetic_source(const SyntheticOptions& options, PairFormat format,
                                                  BayerPattern pattern) {
  return std::make_unique<SyntheticSource>(options, format, pattern);
}

}  // namespace stereo::pipeline
