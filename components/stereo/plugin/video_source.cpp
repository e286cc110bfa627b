// VideoSource: a side-by-side stereo camera or video file through cv::VideoCapture.

#include <opencv2/videoio.hpp>

#include "pair_source.hpp"
#include "pair_writer.hpp"
#include "stereo/error.hpp"

namespace stereo::pipeline {
namespace {

/// @brief Frames of a VideoCapture split into left (left half) and right (right half).
/// VideoCapture owns its frame buffer, so the halves are converted into the payload: one
/// pass per image, the minimum for this source.
/// @note Not thread-safe (one acquisition thread).
class VideoSource final : public PairSource {
 public:
  VideoSource(const std::string& device, bool loop, PairFormat format, BayerPattern pattern)
      : device_(device), loop_(loop), format_(format), pattern_(pattern) {
    const bool is_index = !device.empty() && device.find_first_not_of("0123456789") == std::string::npos;
    const bool opened = is_index ? capture_.open(std::stoi(device)) : capture_.open(device);
    if (!opened) throw Error("video '" + device + "': cannot open it (no such camera or file, or no backend for it)");
    is_file_ = !is_index;
    if (!capture_.read(first_) || first_.empty()) throw Error("video '" + device + "': no frame could be read");
    if (first_.cols % 2 != 0) {
      throw Error("video '" + device + "': a side-by-side frame needs an even width, got " + std::to_string(first_.cols));
    }
    geometry_ = pair_geometry({first_.cols / 2, first_.rows}, format_, pattern_);
    have_first_ = true;
  }

  const FrameGeometry& geometry() const override { return geometry_; }
  std::string describe() const override {
    return "video '" + device_ + "': side-by-side, " + std::to_string(geometry_.width) + "x" +
           std::to_string(geometry_.height) + " per camera" + (loop_ && is_file_ ? ", looping" : "");
  }

  bool fill(std::span<std::byte> payload) override {
    if (have_first_) {
      frame_ = first_;
      have_first_ = false;
    } else if (!capture_.read(frame_) || frame_.empty()) {
      if (!(loop_ && is_file_)) return false;
      capture_.set(cv::CAP_PROP_POS_FRAMES, 0);
      if (!capture_.read(frame_) || frame_.empty()) return false;
    }
    if (frame_.cols != 2 * geometry_.width || frame_.rows != geometry_.height) {
      throw Error("video '" + device_ + "': frame size changed to " + std::to_string(frame_.cols) + "x" +
                  std::to_string(frame_.rows));
    }
    const std::size_t half = payload.size() / 2;
    write_image(frame_.colRange(0, geometry_.width), format_, pattern_, payload.first(half));
    write_image(frame_.colRange(geometry_.width, 2 * geometry_.width), format_, pattern_, payload.subspan(half, half));
    return true;
  }

 private:
  std::string device_;
  bool loop_;
  bool is_file_ = false;
  PairFormat format_;
  BayerPattern pattern_;
  cv::VideoCapture capture_;
  cv::Mat first_, frame_;
  bool have_first_ = false;
  FrameGeometry geometry_;
};

}  // namespace

std::unique_ptr<PairSource> make_video_source(const std::string& device, bool loop, PairFormat format,
                                              BayerPattern pattern) {
  return std::make_unique<VideoSource>(device, loop, format, pattern);
}

}  // namespace stereo::pipeline
