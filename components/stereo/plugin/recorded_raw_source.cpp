// RecordedRawSource: raw frames as a Bumblebee-style camera delivers them (2 or 3 sensors
// byte-interleaved in one 8-bit image, each sensor a Bayer mosaic or gray), recorded to
// lossless single-channel image files (PGM, PNG, TIFF: what camera tools save a raw frame as).

#include <cstring>

#include <opencv2/imgcodecs.hpp>

#include "pair_source.hpp"
#include "stereo/error.hpp"

namespace stereo::pipeline {
namespace {

/// @note Not thread-safe (one acquisition thread).
class RecordedRawSource final : public PairSource {
 public:
  RecordedRawSource(std::vector<std::filesystem::path> files, bool loop, int cameras, bool bayer, BayerPattern pattern)
      : files_(std::move(files)), loop_(loop), cameras_(cameras), bayer_(bayer), pattern_(pattern) {
    if (files_.empty()) throw Error("raw_from = recorded: raw_files names no file");
    if (cameras_ != 2 && cameras_ != 3) throw Error("raw source: cameras must be 2 or 3, got " + std::to_string(cameras_));
    first_ = read(files_.front());
    if (first_.cols % cameras_ != 0) {
      throw Error(files_.front().string() + ": a raw frame " + std::to_string(first_.cols) + " bytes wide cannot hold " +
                  std::to_string(cameras_) + " interleaved cameras (not a multiple of " + std::to_string(cameras_) + ")");
    }
    geometry_.width = first_.cols / cameras_;
    geometry_.height = first_.rows;
    geometry_.stride = static_cast<std::uint32_t>(first_.cols);
    geometry_.pixel_format = icom::PixelFormat::interleaved_stereo8;
    const icom::PixelFormat sensor = bayer_ ? pair_pixel_format(PairFormat::bayer, pattern_) : icom::PixelFormat::gray8;
    geometry_.user_tag = make_tag(FrameKind::raw, cameras_, sensor);
    geometry_.payload_size = static_cast<std::size_t>(first_.cols) * static_cast<std::size_t>(first_.rows);
  }

  const FrameGeometry& geometry() const override { return geometry_; }
  std::string describe() const override {
    return "raw " + std::to_string(cameras_) + "-sensor interleaved (" + (bayer_ ? std::string(to_string(pattern_)) : "gray") +
           ") recorded: " + std::to_string(files_.size()) + " file(s) from " + files_.front().string() + ", " +
           std::to_string(geometry_.width) + "x" + std::to_string(geometry_.height) + " per camera" +
           (loop_ ? ", looping" : "");
  }

  bool fill(std::span<std::byte> payload) override {
    if (next_ == files_.size()) {
      if (!loop_) return false;
      next_ = 0;
    }
    const auto& file = files_[next_++];
    cv::Mat frame = next_ == 1 && !first_.empty() ? first_ : read(file);
    first_.release();  // the first frame was read by the constructor
    if (frame.cols != static_cast<int>(geometry_.stride) || frame.rows != geometry_.height) {
      throw Error(file.string() + ": raw frame is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                  ", the first was " + std::to_string(geometry_.stride) + "x" + std::to_string(geometry_.height));
    }
    for (int y = 0; y < frame.rows; ++y) {
      std::memcpy(payload.data() + static_cast<std::size_t>(y) * geometry_.stride, frame.ptr(y), geometry_.stride);
    }
    return true;
  }

 private:
  static cv::Mat read(const std::filesystem::path& file) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) throw Error(file.string() + ": raw frame file not found");
    cv::Mat image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    if (image.empty()) throw Error(file.string() + ": not a readable image (corrupt, or a format OpenCV cannot decode)");
    if (image.type() != CV_8UC1) {
      throw Error(file.string() + ": a raw frame is one 8-bit channel of interleaved sensor bytes; this image has " +
                  std::to_string(image.channels()) + " channel(s) of " + std::to_string(image.elemSize1() * 8) + " bits");
    }
    return image;
  }

  std::vector<std::filesystem::path> files_;
  bool loop_;
  int cameras_;
  bool bayer_;
  BayerPattern pattern_;
  cv::Mat first_;
  std::size_t next_ = 0;
  FrameGeometry geometry_;
};

}  // namespace

std::unique_ptr<PairSource> make_recorded_raw_source(std::vector<std::filesystem::path> files, bool loop, int cameras,
                                                     bool bayer, BayerPattern pattern) {
  return std::make_unique<RecordedRawSource>(std::move(files), loop, cameras, bayer, pattern);
}

}  // namespace stereo::pipeline
