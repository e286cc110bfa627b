// acquisition: produces stereo frames (files, video, synthetic scene, Bumblebee-style raw)
// at the configured rate, written in place into loaned icom slots.

#include <time.h>

#include <compage/component.hpp>

#include "pair_source.hpp"
#include "stereo/error.hpp"

namespace stereo::pipeline {

/// @brief The acquisition component (periodic): one frame per step.
/// @note compage runs it in one thread; not used concurrently.
class Acquisition : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 10;

  static compage::Schema parameters() {
    using compage::Parameter;
    return {
        Parameter::string("source", "files", "where frames come from").choices({"files", "video", "synthetic", "raw"}),
        Parameter::strings("left", {}, "files: left images (names or glob patterns, in order)"),
        Parameter::strings("right", {}, "files: right images, as many as left"),
        Parameter::string("pairs", "", "files: glob of the left images; each right image is named by replacing pair_left with pair_right"),
        Parameter::string("pair_left", "left", "files: the part of a left file name that names it left"),
        Parameter::string("pair_right", "right", "files: what replaces pair_left in the right file name"),
        Parameter::boolean("loop", false, "files, video file: start again after the last frame"),
        Parameter::integer("count", 0, "frames to publish, then this instance is done; 0 = until the source ends").min(0),
        Parameter::string("format", "bgr", "pixels of the pair frames").choices({"gray", "bgr", "bayer"}),
        Parameter::string("bayer_pattern", "rggb", "mosaic of format = bayer and of raw sensors; none = gray raw sensors")
            .choices({"rggb", "bggr", "grbg", "gbrg", "none"}),
        Parameter::string("video", "0", "video: camera index or video file (side by side: left half, right half)"),
        Parameter::string("raw_from", "synthetic",
                          "raw: synthetic or files (pairs interleaved here), or recorded (raw frames as the camera "
                          "sent them, from raw_files)")
            .choices({"synthetic", "files", "recorded"}),
        Parameter::strings("raw_files", {},
                           "raw, raw_from = recorded: 8-bit single-channel images of interleaved sensor bytes "
                           "(names or glob patterns, in order)"),
        Parameter::integer("cameras", 2, "raw: sensors interleaved in one image").range(2, 3),
        Parameter::integers("byte_map", {0, 1}, "raw: camera of byte i of each pixel group (a permutation)").range(0, 2),
        Parameter::integer("width", 640, "synthetic: image width").range(16, 8192),
        Parameter::integer("height", 480, "synthetic: image height").range(16, 8192),
        Parameter::integer("min_disparity", 4, "synthetic: disparity of the background").range(0, 255),
        Parameter::integer("max_disparity", 40, "synthetic: disparity of the nearest plane").range(0, 255),
        Parameter::integer("seed", 1, "synthetic: random-dot seed").range(0, 4294967295.0),
        Parameter::string("ground_truth", "", "synthetic: write its exact disparity here (KITTI 16-bit PNG, 0 = occluded)"),
        Parameter::string("on_error", "skip", "a bad frame during the run: log it and go on, or fail the instance")
            .choices({"skip", "stop"}),
    };
  }
  static compage::Ports ports() {
    return {compage::Port::pusher<icom::Frame>("frames", "stereo frames (pair or raw layout, stereo_frames.hpp)")};
  }

  explicit Acquisition(compage::Context& ctx)
      : PeriodicComponent(ctx),
        out_(ctx.pusher<icom::Frame>("frames")),
        count_(param<std::uint64_t>("count")),
        stop_on_error_(param<std::string>("on_error") == "stop") {
    source_ = make_source();
    check_capacity();
    log().info("{}; {} bytes per frame", source_->describe(), source_->geometry().payload_size);
  }

  ~Acquisition() override {
    log().info("published {} frame(s), {} bad frame(s) skipped, {} not published", published_, bad_, unpublished_);
  }

  void step() override {
    if (done_) return;
    const FrameGeometry& g = source_->geometry();
    auto loan = out_.loan(g.payload_size);
    if (!loan) {
      ++unpublished_;
      log().warn("no slot for frame {}: {}", sequence_ + 1, loan.error().message());
      return;
    }
    auto& header = loan->header();
    header.timestamp_ns = monotonic_ns();  // acquisition time: before the pixels are read
    header.width = static_cast<std::uint32_t>(g.width);
    header.height = static_cast<std::uint32_t>(g.height);
    header.stride = g.stride;
    header.pixel_format = g.pixel_format;
    header.user_tag = g.user_tag;
    bool more = false;
    try {
      more = source_->fill(loan->payload());
    } catch (const std::exception& e) {
      ++bad_;
      if (stop_on_error_) throw;
      log().error("skipping a frame: {}", e.what());
      return;  // the loan goes back unpublished
    }
    if (!more) {
      finish("the source has no more frames");
      return;
    }
    header.sequence = ++sequence_;
    if (auto published = out_.publish(std::move(*loan)); !published) {
      ++unpublished_;
      log().warn("frame {} not published: {}", sequence_, published.error().message());
    } else {
      ++published_;
    }
    if (count_ != 0 && sequence_ >= count_) finish("published the frames asked for");
  }

 private:
  static std::int64_t monotonic_ns() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  }

  void finish(const char* why) {
    done_ = true;
    log().info("{}: {} frame(s); this instance is done", why, published_);
    context().request_stop();
  }

  std::vector<std::filesystem::path> right_names(const std::vector<std::filesystem::path>& left) const {
    const auto from = param<std::string>("pair_left");
    const auto to = param<std::string>("pair_right");
    std::vector<std::filesystem::path> right;
    for (const auto& file : left) {
      std::string name = file.filename().string();
      const auto at = name.rfind(from);
      if (from.empty() || at == std::string::npos) {
        throw Error("pairs: file name '" + file.string() + "' does not contain '" + from + "' (pair_left)");
      }
      name.replace(at, from.size(), to);
      right.push_back(file.parent_path() / name);
    }
    return right;
  }

  std::unique_ptr<PairSource> file_source(PairFormat format, BayerPattern pattern) const {
    std::vector<std::filesystem::path> left, right;
    const auto pairs = param<std::string>("pairs");
    if (!pairs.empty()) {
      left = expand_file_list({pairs});
      right = right_names(left);
    } else {
      left = expand_file_list(param<compage::StringList>("left"));
      right = expand_file_list(param<compage::StringList>("right"));
    }
    return make_file_source(std::move(left), std::move(right), param<bool>("loop"), format, pattern);
  }

  std::unique_ptr<PairSource> synthetic_source(PairFormat format, BayerPattern pattern) const {
    SyntheticOptions o;
    o.width = param<int>("width");
    o.height = param<int>("height");
    o.min_disparity = param<int>("min_disparity");
    o.max_disparity = param<int>("max_disparity");
    o.seed = param<std::uint32_t>("seed");
    o.ground_truth = param<std::string>("ground_truth");
    return make_synthetic_source(o, format, pattern);
  }

  std::unique_ptr<PairSource> make_source() const {
    const auto source = param<std::string>("source");
    const auto pattern_name = param<std::string>("bayer_pattern");
    const bool bayer = pattern_name != "none";
    const BayerPattern pattern = bayer ? parse_bayer_pattern(pattern_name) : BayerPattern::rggb;
    PairFormat format = parse_pair_format(param<std::string>("format"));
    if (format == PairFormat::bayer && !bayer) throw Error("format = bayer needs a bayer_pattern other than none");
    if (source == "files") return file_source(format, pattern);
    if (source == "video") return make_video_source(param<std::string>("video"), param<bool>("loop"), format, pattern);
    if (source == "synthetic") return synthetic_source(format, pattern);
    // raw: the sensors' images come as gray (gray sensors) or colour (to be mosaiced).
    if (param<std::string>("raw_from") == "recorded") {
      return make_recorded_raw_source(expand_file_list(param<compage::StringList>("raw_files")), param<bool>("loop"),
                                      param<int>("cameras"), bayer, pattern);
    }
    const PairFormat sensors = bayer ? PairFormat::bgr : PairFormat::gray;
    auto inner = param<std::string>("raw_from") == "files" ? file_source(sensors, pattern) : synthetic_source(sensors, pattern);
    std::vector<int> byte_map;
    for (auto b : param<compage::IntegerList>("byte_map")) byte_map.push_back(static_cast<int>(b));
    return make_raw_source(std::move(inner), param<int>("cameras"), std::move(byte_map), bayer, pattern);
  }

  /// A frame larger than the topic's max_payload would be refused at every step: say so now.
  void check_capacity() {
    const std::size_t bytes = source_->geometry().payload_size;
    auto loan = out_.loan(bytes);
    if (!loan && loan.error().code() == icom::Errc::too_large) {
      throw Error("frames of " + std::to_string(bytes) + " bytes do not fit topic '" + std::string(loan.error().topic()) +
                  "': set max_payload >= " + std::to_string(bytes) + " in its [topic:...] section");
    }
  }

  icom::Pusher<icom::Frame> out_;
  std::uint64_t count_;
  bool stop_on_error_;
  std::unique_ptr<PairSource> source_;
  std::uint64_t sequence_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t bad_ = 0;
  std::uint64_t unpublished_ = 0;
  bool done_ = false;
};

}  // namespace stereo::pipeline

COMPAGE_COMPONENT(acquisition, stereo::pipeline::Acquisition,
                  "stereo frames from files, a video/camera, a synthetic scene or a raw Bumblebee stream, by loan")
