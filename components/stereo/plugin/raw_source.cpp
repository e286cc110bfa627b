// RawSource: Bumblebee-style raw frames (2 or 3 Bayer sensors byte-interleaved), generated
// from another source's pairs so the raw path is testable without the camera.

#include <array>

#include "pair_source.hpp"
#include "pair_writer.hpp"
#include "stereo/deinterleave.hpp"
#include "stereo/error.hpp"

namespace stereo::pipeline {
namespace {

/// @brief Pulls a gray or BGR pair from `sensors`, mosaics each image and interleaves the
/// cameras straight into the payload (stereo::interleave writes the raw rows in place).
/// @note Not thread-safe (one acquisition thread).
class RawSource final : public PairSource {
 public:
  RawSource(std::unique_ptr<PairSource> sensors, int cameras, std::vector<int> byte_map, bool bayer,
            BayerPattern pattern)
      : sensors_(std::move(sensors)), cameras_(cameras), byte_map_(std::move(byte_map)), bayer_(bayer), pattern_(pattern) {
    if (cameras_ != 2 && cameras_ != 3) throw Error("raw source: cameras must be 2 or 3, got " + std::to_string(cameras_));
    if (static_cast<int>(byte_map_.size()) != cameras_) {
      throw Error("raw source: byte_map has " + std::to_string(byte_map_.size()) + " entries, cameras = " +
                  std::to_string(cameras_));
    }
    const FrameGeometry& in = sensors_->geometry();
    pair_.resize(in.payload_size);
    sensor_format_ = in.pixel_format;
    geometry_.width = in.width;
    geometry_.height = in.height;
    geometry_.stride = static_cast<std::uint32_t>(in.width * cameras_);
    geometry_.pixel_format = icom::PixelFormat::interleaved_stereo8;
    const icom::PixelFormat sensor = bayer_ ? pair_pixel_format(PairFormat::bayer, pattern_) : icom::PixelFormat::gray8;
    geometry_.user_tag = make_tag(FrameKind::raw, cameras_, sensor);
    geometry_.payload_size = static_cast<std::size_t>(geometry_.stride) * static_cast<std::size_t>(in.height);
    for (auto& m : mono_) m.create(in.height, in.width, CV_8UC1);
    // Fails now, with the library's message, if byte_map is not a permutation.
    std::vector<cv::Mat> probe(static_cast<std::size_t>(cameras_), mono_[0]);
    (void)interleave(probe, byte_map_);
  }

  const FrameGeometry& geometry() const override { return geometry_; }
  std::string describe() const override {
    return "raw " + std::to_string(cameras_) + "-sensor interleaved (" + (bayer_ ? std::string(to_string(pattern_)) : "gray") +
           ") from " + sensors_->describe();
  }

  bool fill(std::span<std::byte> payload) override {
    if (!sensors_->fill(pair_)) return false;
    const FrameGeometry& in = sensors_->geometry();
    const int type = sensor_format_ == icom::PixelFormat::bgr8 ? CV_8UC3 : CV_8UC1;
    const std::size_t half = pair_.size() / 2;
    const cv::Mat left(in.height, in.width, type, pair_.data());
    const cv::Mat right(in.height, in.width, type, pair_.data() + half);
    const PairFormat sensor = bayer_ ? PairFormat::bayer : PairFormat::gray;
    write_image(left, sensor, pattern_, as_bytes(mono_[0]));
    write_image(right, sensor, pattern_, as_bytes(mono_[1]));
    std::array<ConstGrayView, 3> views{};
    for (int c = 0; c < cameras_; ++c) views[static_cast<std::size_t>(c)] = view<const std::uint8_t>(mono_[c == 2 ? 0 : c]);
    const GrayView raw(reinterpret_cast<std::uint8_t*>(payload.data()), geometry_.width * cameras_, geometry_.height,
                       static_cast<std::ptrdiff_t>(geometry_.stride));
    interleave(std::span<const ConstGrayView>(views.data(), static_cast<std::size_t>(cameras_)), byte_map_, raw);
    return true;
  }

 private:
  static std::span<std::byte> as_bytes(cv::Mat& m) { return {reinterpret_cast<std::byte*>(m.data), m.total() * m.elemSize()}; }

  std::unique_ptr<PairSource> sensors_;
  int cameras_;
  std::vector<int> byte_map_;
  bool bayer_;
  BayerPattern pattern_;
  icom::PixelFormat sensor_format_ = icom::PixelFormat::unknown;
  std::vector<std::byte> pair_;
  std::array<cv::Mat, 2> mono_;
  FrameGeometry geometry_;
};

}  // namespace

std::unique_ptr<PairSource> make_raw_source(std::unique_ptr<PairSource> sensors, int cameras,
                                            std::vector<int> byte_map, bool bayer, BayerPattern pattern) {
  return std::make_unique<RawSource>(std::move(sensors), cameras, std::move(byte_map), bayer, pattern);
}

}  // namespace stereo::pipeline
