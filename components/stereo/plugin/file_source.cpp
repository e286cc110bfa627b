// FileSource: left/right image files, decoded by OpenCV straight into the loaned payload.

#include <fstream>
#include <iterator>

#include <opencv2/imgcodecs.hpp>

#include "pair_source.hpp"
#include "stereo/error.hpp"

namespace stereo::pipeline {
namespace {

std::string size_text(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

/// @brief Stereo pairs from two file lists, in order, optionally looping.
/// @note Not thread-safe (one acquisition thread).
class FileSource final : public PairSource {
 public:
  FileSource(std::vector<std::filesystem::path> left, std::vector<std::filesystem::path> right, bool loop,
             PairFormat format, BayerPattern pattern)
      : left_(std::move(left)), right_(std::move(right)), loop_(loop), format_(format), pattern_(pattern) {
    if (left_.empty()) throw Error("files source: no left image given (set left = ... or pairs = ...)");
    if (left_.size() != right_.size()) {
      throw Error("files source: " + std::to_string(left_.size()) + " left images but " + std::to_string(right_.size()) +
                  " right images");
    }
    for (const auto* list : {&left_, &right_}) {
      for (const auto& file : *list) {
        std::error_code ec;
        if (!std::filesystem::is_regular_file(file, ec)) throw Error("image file '" + file.string() + "': no such file");
      }
    }
    // The first pair fixes the geometry of every frame; decoding it here also catches a
    // corrupt first file or mismatched sizes before the system starts.
    const cv::Mat l = decode_alone(left_[0]);
    const cv::Mat r = decode_alone(right_[0]);
    if (l.size() != r.size()) {
      throw Error("stereo pair '" + left_[0].string() + "' (" + size_text(l.size()) + ") and '" + right_[0].string() +
                  "' (" + size_text(r.size()) + "): left and right sizes differ");
    }
    size_ = l.size();
    geometry_.width = size_.width;
    geometry_.height = size_.height;
    const int channels = format_ == PairFormat::bgr ? 3 : 1;
    geometry_.stride = static_cast<std::uint32_t>(size_.width * channels);
    geometry_.pixel_format = pair_pixel_format(format_, pattern_);
    geometry_.user_tag = make_tag(FrameKind::pair);
    geometry_.payload_size = 2 * static_cast<std::size_t>(geometry_.stride) * static_cast<std::size_t>(size_.height);
  }

  const FrameGeometry& geometry() const override { return geometry_; }
  std::string describe() const override {
    return "files: " + std::to_string(left_.size()) + " pair(s) of " + size_text(size_) + " from '" + left_[0].string() +
           "'" + (loop_ ? ", looping" : "");
  }

  bool fill(std::span<std::byte> payload) override {
    if (next_ == left_.size()) {
      if (!loop_) return false;
      next_ = 0;
    }
    const std::size_t index = next_++;
    const std::size_t half = payload.size() / 2;
    decode_into(left_[index], payload.first(half));
    decode_into(right_[index], payload.subspan(half, half));
    return true;
  }

 private:
  int decode_flags(bool color) const {
    // Orientation ignored: an EXIF rotation would make OpenCV reallocate (and transpose).
    return (color ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE) | cv::IMREAD_IGNORE_ORIENTATION;
  }
  bool color() const { return format_ != PairFormat::gray; }

  void read_bytes(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error("image file '" + file.string() + "': cannot open it");
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::size_t>(in.tellg());
    in.seekg(0);
    bytes_.resize(size);  // reused between frames: no allocation once it is large enough
    if (size == 0 || !in.read(reinterpret_cast<char*>(bytes_.data()), static_cast<std::streamsize>(size))) {
      throw Error("image file '" + file.string() + "': cannot read it (empty or truncated)");
    }
  }

  cv::Mat decode_alone(const std::filesystem::path& file) {
    read_bytes(file);
    cv::Mat image;
    try {
      image = cv::imdecode(bytes_, decode_flags(color()));
    } catch (const cv::Exception& e) {
      throw Error("image file '" + file.string() + "': cannot decode it (" + e.msg + ")");
    }
    if (image.empty()) throw Error("image file '" + file.string() + "': not an image OpenCV can decode (corrupt?)");
    return image;
  }

  void decode_into(const std::filesystem::path& file, std::span<std::byte> out) {
    read_bytes(file);
    const int type = color() ? CV_8UC3 : CV_8UC1;
    cv::Mat target = format_ == PairFormat::bayer ? bgr_scratch_ : cv::Mat(size_, type, out.data());
    void* const before = target.data;
    // OpenCV leaves a preallocated target untouched when it cannot even read the header:
    // mark the first row so that case is seen (a real image matching it is confirmed by a
    // second, allocating decode, which does report failure).
    cv::Mat sentinel;
    if (!target.empty()) {
      const cv::Mat first_row = target.row(0);
      for (std::size_t i = 0; i < first_row.total() * first_row.elemSize(); ++i) {
        first_row.data[i] = static_cast<std::uint8_t>(0xA5 ^ (i * 29));
      }
      sentinel = first_row.clone();
    }
    try {
      // imdecode decodes into `target` when its size and type match (Mat::create keeps the
      // buffer): the pixels land in the loaned slot without a copy.
      cv::imdecode(bytes_, decode_flags(color()), &target);
    } catch (const cv::Exception& e) {
      throw Error("image file '" + file.string() + "': cannot decode it (" + e.msg + ")");
    }
    const bool untouched = !sentinel.empty() && !target.empty() && target.data == before && cv::norm(target.row(0), sentinel, cv::NORM_INF) == 0;
    if (target.empty() || (untouched && cv::imdecode(bytes_, decode_flags(color())).empty())) {
      throw Error("image file '" + file.string() + "': not an image OpenCV can decode (corrupt?)");
    }
    if (target.size() != size_) {
      throw Error("image file '" + file.string() + "' is " + size_text(target.size()) + ", the sequence is " +
                  size_text(size_));
    }
    if (format_ == PairFormat::bayer) {
      bgr_scratch_ = target;  // simulation of a Bayer camera: mosaic the decoded colours
      const cv::Mat mosaic = mosaic_bayer(target, pattern_);
      mosaic.copyTo(cv::Mat(size_, CV_8UC1, out.data()));
    } else if (target.data != before) {
      throw Error("image file '" + file.string() + "': decoder did not write in place");  // not expected
    }
  }

  std::vector<std::filesystem::path> left_, right_;
  bool loop_;
  PairFormat format_;
  BayerPattern pattern_;
  cv::Size size_;
  FrameGeometry geometry_;
  std::size_t next_ = 0;
  std::vector<std::uint8_t> bytes_;
  cv::Mat bgr_scratch_;
};

}  // namespace

std::unique_ptr<PairSource> make_file_source(std::vector<std::filesystem::path> left,
                                             std::vector<std::filesystem::path> right, bool loop, PairFormat format,
                                             BayerPattern pattern) {
  return std::make_unique<FileSource>(std::move(left), std::move(right), loop, format, pattern);
}

}  // namespace stereo::pipeline
