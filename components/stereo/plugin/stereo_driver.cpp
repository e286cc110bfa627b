// stereo: the accelerator driver. Pulls stereo frames (PUSH-PULL, so replicas share the
// work), runs deinterleave -> demosaic -> gray -> rectification -> matching, and pushes
// result frames written in place in the loaned slot.

#include <array>
#include <cstring>
#include <optional>

#include <compage/component.hpp>
#include <opencv2/imgproc.hpp>

#include "lightness.hpp"
#include "stage_clock.hpp"
#include "stereo/census_matcher.hpp"
#include "stereo/deinterleave.hpp"
#include "stereo/demosaic.hpp"
#include "stereo/error.hpp"
#include "stereo/matcher.hpp"
#include "stereo/rectifier.hpp"
#include "stereo_frames.hpp"

namespace stereo::pipeline {
namespace {

std::optional<BayerPattern> bayer_of(icom::PixelFormat f) {
  switch (f) {
    case icom::PixelFormat::bayer_rggb8: return BayerPattern::rggb;
    case icom::PixelFormat::bayer_bggr8: return BayerPattern::bggr;
    case icom::PixelFormat::bayer_grbg8: return BayerPattern::grbg;
    case icom::PixelFormat::bayer_gbrg8: return BayerPattern::gbrg;
    default: return std::nullopt;
  }
}

/// A frame that does not fit its own header: skipped or fatal per on_error.
struct BadFrame : Error {
  using Error::Error;
};

}  // namespace

/// @brief The stereo stage (free-running).
/// @note compage runs each replica in its own thread with its own instance; nothing shared.
class StereoDriver : public compage::Component {
 public:
  static compage::Schema parameters() {
    using compage::Parameter;
    const MatcherParameters d;
    return {
        Parameter::string("backend", "census", "matcher").choices({"census", "opencv-bm", "opencv-sgbm"}),
        Parameter::integer("min_disparity", d.min_disparity, "smallest disparity searched (census: >= 0)").range(-256, 256),
        Parameter::integer("num_disparities", d.num_disparities, "disparities searched, a multiple of 16").range(16, 256),
        Parameter::integer("window_size", d.window_size, "odd side of the matching window").range(1, 51),
        Parameter::integer("uniqueness_ratio", d.uniqueness_ratio, "percent margin of the best match; 0 = off").range(0, 100),
        Parameter::integer("lr_tolerance", d.lr_tolerance, "left-right check tolerance in pixels; -1 = off").range(-1, 256),
        Parameter::integer("speckle_window", d.speckle_window, "largest speckle region removed (pixels); 0 = off").range(0, 100000),
        Parameter::integer("speckle_range", d.speckle_range, "disparity step inside one speckle region").range(0, 256),
        Parameter::boolean("subpixel", d.subpixel, "subpixel refinement"),
        Parameter::integer("threads", 0, "threads of rectification and matching; 0 = all cores").range(0, 256),
        Parameter::string("calibration", "", "stereo calibration file (compage-calibrate); empty = images already rectified"),
        Parameter::string("demosaic", "bilinear", "Bayer frames: bilinear demosaic + lightness, or match the mosaic as gray")
            .choices({"bilinear", "none"}),
        Parameter::string("gray", "lightness", "BGR frames: gray by lightness (max+min)/2 or by luma (cv::cvtColor)")
            .choices({"lightness", "luma"}),
        Parameter::integers("byte_map", {0, 1}, "raw frames: camera of byte i of each pixel group").range(0, 2),
        Parameter::integer("left_camera", 0, "raw frames: camera used as left").range(0, 2),
        Parameter::integer("right_camera", 1, "raw frames: camera used as right").range(0, 2),
        Parameter::string("bayer_pattern", "auto", "raw frames: sensor mosaic; auto = as the frame says")
            .choices({"auto", "rggb", "bggr", "grbg", "gbrg", "none"}),
        Parameter::string("on_error", "skip", "a frame that cannot be processed: log and drop it, or fail the instance")
            .choices({"skip", "stop"}),
    };
  }
  static compage::Ports ports() {
    return {compage::Port::puller<icom::Frame>("frames", "stereo frames (pair or raw)"),
            compage::Port::pusher<icom::Frame>("disparity", "result frames: disparity + rectified left")};
  }

  explicit StereoDriver(compage::Context& ctx)
      : Component(ctx),
        in_(ctx.puller<icom::Frame>("frames")),
        out_(ctx.pusher<icom::Frame>("disparity")),
        stop_on_error_(param<std::string>("on_error") == "stop"),
        demosaic_(param<std::string>("demosaic") == "bilinear"),
        lightness_(param<std::string>("gray") == "lightness"),
        left_camera_(param<int>("left_camera")),
        right_camera_(param<int>("right_camera")),
        bayer_override_(param<std::string>("bayer_pattern")) {
    MatcherParameters p;
    p.min_disparity = param<int>("min_disparity");
    p.num_disparities = param<int>("num_disparities");
    p.window_size = param<int>("window_size");
    p.uniqueness_ratio = param<int>("uniqueness_ratio");
    p.lr_tolerance = param<int>("lr_tolerance");
    p.speckle_window = param<int>("speckle_window");
    p.speckle_range = param<int>("speckle_range");
    p.subpixel = param<bool>("subpixel");
    p.threads = param<int>("threads");
    p.validate();  // throws naming the parameter: the instance fails to initialise
    matcher_ = make_matcher(param<std::string>("backend"), p);
    census_ = dynamic_cast<CensusMatcher*>(matcher_.get());
    for (auto b : param<compage::IntegerList>("byte_map")) byte_map_.push_back(static_cast<int>(b));
    if (left_camera_ == right_camera_) throw Error("left_camera and right_camera are both " + std::to_string(left_camera_));
    if (const auto file = param<std::string>("calibration"); !file.empty()) {
      rectifier_.emplace(StereoCalibration::load(file), p.threads);
      log().info("calibration '{}' for {}x{} images (rms {:.3f} px)", file, rectifier_->image_size().width,
                 rectifier_->image_size().height, rectifier_->calibration().rms);
    }
    log().info("backend {}, disparities {}..{}, window {}", matcher_->name(), p.min_disparity,
               p.min_disparity + p.num_disparities - 1, p.window_size);
  }

  ~StereoDriver() override {
    if (frames_ == 0) {
      log().info("no frame processed");
      return;
    }
    const double n = static_cast<double>(frames_);
    log().info(
        "{} frame(s), {} dropped; mean ms per frame: deinterleave {:.2f}, demosaic {:.2f}, gray {:.2f}, rectify {:.2f}, "
        "features {:.2f}, matching {:.2f}, speckle {:.2f}, total {:.2f}",
        frames_, dropped_, sum_.deinterleave / n, sum_.demosaic / n, sum_.gray / n, sum_.rectify / n, sum_.features / n,
        sum_.matching / n, sum_.speckle / n, sum_.total / n);
  }

  void run() override {
    while (!stop_requested()) {
      auto sample = in_.receive(std::chrono::milliseconds(200));
      if (!sample) continue;  // timeout or stopped: the loop condition decides
      auto iteration = context().measure_iteration();
      try {
        process(*sample);
      } catch (const BadFrame& e) {
        ++dropped_;
        if (stop_on_error_) throw;
        log().error("frame {} dropped: {}", sample->header().sequence, e.what());
      }
    }
  }

 private:
  /// Left and right images of one stage, as views (into the payload or a work buffer).
  struct Pair {
    ConstGrayView left, right;
    ConstBgrView left_bgr, right_bgr;
    icom::PixelFormat format = icom::PixelFormat::gray8;
  };

  static GrayView gray_view(cv::Mat& m) { return view<std::uint8_t>(m); }

  Pair unpack(const icom::FrameSample& sample, StageTimes& t, StageClock& clock) {
    const auto& h = sample.header();
    if (!tag_valid(h.user_tag)) throw BadFrame("not a stereo frame (user_tag " + std::to_string(h.user_tag) + ")");
    const int w = static_cast<int>(h.width), ht = static_cast<int>(h.height);
    const auto* data = reinterpret_cast<const std::uint8_t*>(sample.payload().data());
    const std::size_t bytes = sample.payload().size();
    if (w <= 0 || ht <= 0) throw BadFrame("empty frame");
    Pair p;
    if (tag_kind(h.user_tag) == FrameKind::raw) {
      const int n = tag_cameras(h.user_tag);
      if (n != 2 && n != 3) throw BadFrame("raw frame with " + std::to_string(n) + " cameras");
      if (h.stride < static_cast<std::uint32_t>(n * w) || bytes < static_cast<std::size_t>(h.stride) * static_cast<std::size_t>(ht)) {
        throw BadFrame("raw frame payload does not hold " + std::to_string(ht) + " rows of " + std::to_string(h.stride) + " bytes");
      }
      if (static_cast<int>(byte_map_.size()) != n) {
        throw Error("byte_map has " + std::to_string(byte_map_.size()) + " entries but the raw frames have " +
                    std::to_string(n) + " cameras");  // configuration: fatal
      }
      if (left_camera_ >= n || right_camera_ >= n) throw Error("left_camera/right_camera beyond the " + std::to_string(n) + " cameras");
      std::array<GrayView, 3> cams{};
      for (int c = 0; c < n; ++c) {
        cameras_[static_cast<std::size_t>(c)].create(ht, w, CV_8UC1);
        cams[static_cast<std::size_t>(c)] = gray_view(cameras_[static_cast<std::size_t>(c)]);
      }
      deinterleave(ConstGrayView(data, n * w, ht, static_cast<std::ptrdiff_t>(h.stride)), byte_map_,
                   std::span<const GrayView>(cams.data(), static_cast<std::size_t>(n)));
      t.deinterleave = clock.lap();
      p.left = cams[static_cast<std::size_t>(left_camera_)];
      p.right = cams[static_cast<std::size_t>(right_camera_)];
      p.format = tag_sensor(h.user_tag);
      if (bayer_override_ == "none") {
        p.format = icom::PixelFormat::gray8;
      } else if (bayer_override_ != "auto") {
        p.format = bayer_format(parse_bayer_pattern(bayer_override_));
      }
      return p;
    }
    if (tag_kind(h.user_tag) != FrameKind::pair) throw BadFrame("neither a pair nor a raw frame");
    const int bpp = bytes_per_pixel(h.pixel_format);
    if (bpp == 0) throw BadFrame("pixel format " + std::to_string(static_cast<unsigned>(h.pixel_format)) + " of a pair frame");
    const std::size_t half = static_cast<std::size_t>(h.stride) * static_cast<std::size_t>(ht);
    if (h.stride < static_cast<std::uint32_t>(bpp * w) || bytes < 2 * half) {
      throw BadFrame("pair frame payload of " + std::to_string(bytes) + " bytes does not hold two " + std::to_string(w) +
                     "x" + std::to_string(ht) + " images");
    }
    p.format = h.pixel_format;
    const auto stride = static_cast<std::ptrdiff_t>(h.stride);
    if (bpp == 3) {
      p.left_bgr = ConstBgrView(reinterpret_cast<const Bgr8*>(data), w, ht, stride);
      p.right_bgr = ConstBgrView(reinterpret_cast<const Bgr8*>(data + half), w, ht, stride);
    } else {
      p.left = ConstGrayView(data, w, ht, stride);
      p.right = ConstGrayView(data + half, w, ht, stride);
    }
    return p;
  }

  static icom::PixelFormat bayer_format(BayerPattern b) {
    switch (b) {
      case BayerPattern::rggb: return icom::PixelFormat::bayer_rggb8;
      case BayerPattern::bggr: return icom::PixelFormat::bayer_bggr8;
      case BayerPattern::grbg: return icom::PixelFormat::bayer_grbg8;
      case BayerPattern::gbrg: return icom::PixelFormat::bayer_gbrg8;
    }
    return icom::PixelFormat::gray8;
  }

  /// Gray left/right: the demosaic or gray stage, or the input itself when already gray.
  void to_gray(Pair& p, StageTimes& t, StageClock& clock) {
    const cv::Size size = p.format == icom::PixelFormat::bgr8 ? p.left_bgr.size() : p.left.size();
    if (p.format == icom::PixelFormat::bgr8) {
      gray_[0].create(size, CV_8UC1);
      gray_[1].create(size, CV_8UC1);
      if (lightness_) {
        bgr_to_gray_lightness(p.left_bgr, gray_view(gray_[0]));
        bgr_to_gray_lightness(p.right_bgr, gray_view(gray_[1]));
      } else {
        cv::cvtColor(to_mat(p.left_bgr), gray_[0], cv::COLOR_BGR2GRAY);
        cv::cvtColor(to_mat(p.right_bgr), gray_[1], cv::COLOR_BGR2GRAY);
      }
      t.gray = clock.lap();
    } else if (const auto pattern = bayer_of(p.format); pattern && demosaic_) {
      gray_[0].create(size, CV_8UC1);
      gray_[1].create(size, CV_8UC1);
      demosaic_gray_lightness(p.left, *pattern, gray_view(gray_[0]));
      demosaic_gray_lightness(p.right, *pattern, gray_view(gray_[1]));
      t.demosaic = clock.lap();
    } else {
      return;  // gray already (or a mosaic matched as it is)
    }
    p.left = gray_view(gray_[0]);
    p.right = gray_view(gray_[1]);
  }

  /// Checks done once per image size; failures are configuration errors (fatal).
  void prepare(cv::Size size) {
    if (size == prepared_) return;
    if (rectifier_) rectifier_->check_size(size);
    matcher_->parameters().validate(size.width);
    prepared_ = size;
  }

  void process(const icom::FrameSample& sample) {
    StageClock clock;
    StageTimes t;
    const auto& h = sample.header();
    const std::uint64_t sequence = h.sequence;
    const std::int64_t acquired = h.timestamp_ns;
    Pair p = unpack(sample, t, clock);
    to_gray(p, t, clock);
    const cv::Size size = p.left.size();
    prepare(size);

    auto loan = out_.loan(result_payload_size(size.width, size.height));
    if (!loan) {
      if (loan.error().code() == icom::Errc::too_large) {
        throw Error("result frames of " + std::to_string(result_payload_size(size.width, size.height)) +
                    " bytes do not fit topic '" + std::string(loan.error().topic()) + "': set its max_payload");
      }
      throw BadFrame(std::string("no slot for the result: ") + std::string(loan.error().message()));
    }
    ResultLayout<std::byte> out(loan->payload(), size.width, size.height);
    const GrayView rect_left(reinterpret_cast<std::uint8_t*>(out.left()), size.width, size.height);
    ConstGrayView rect_right = p.right;
    if (rectifier_) {
      rectified_right_.create(size, CV_8UC1);
      rectifier_->rectify_left(p.left, rect_left);
      rectifier_->rectify_right(p.right, gray_view(rectified_right_));
      rect_right = gray_view(rectified_right_);
      t.rectify = clock.lap();
    } else {
      to_mat(p.left).copyTo(to_mat(rect_left));  // the result carries the left image
    }
    const Disparity16View disparity(out.disparity(), size.width, size.height);
    matcher_->compute(ConstGrayView(rect_left), rect_right, disparity);
    if (census_ != nullptr) {
      t.features = static_cast<float>(census_->timings().features);
      t.matching = static_cast<float>(census_->timings().matching);
      t.speckle = static_cast<float>(census_->timings().speckle);
      (void)clock.lap();
    } else {
      t.matching = clock.lap();
    }
    t.total = clock.total();

    ResultInfo& info = *new (out.info()) ResultInfo{};
    info.replica = static_cast<std::uint32_t>(context().replica());
    info.min_disparity = matcher_->parameters().min_disparity;
    info.num_disparities = matcher_->parameters().num_disparities;
    info.times = t;
    set_backend(info, matcher_->name());
    // census refines to 1/256 px (the KITTI unit), OpenCV's matchers to 1/16 px.
    info.delta_d = !matcher_->parameters().subpixel ? 1.0f : census_ != nullptr ? 1.0f / 256 : 1.0f / 16;
    if (rectifier_ && !rectifier_->calibration().Q.empty()) {
      const cv::Mat& q = rectifier_->calibration().Q;
      for (int i = 0; i < 16; ++i) info.q[i] = q.at<double>(i / 4, i % 4);
      info.has_q = 1;
    }
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    info.processed_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;

    auto& rh = loan->header();
    rh.sequence = sequence;
    rh.timestamp_ns = acquired;
    rh.width = static_cast<std::uint32_t>(size.width);
    rh.height = static_cast<std::uint32_t>(size.height);
    rh.stride = static_cast<std::uint32_t>(size.width * 2);
    rh.pixel_format = icom::PixelFormat::gray16;
    rh.user_tag = make_tag(FrameKind::result);
    if (auto published = out_.publish(std::move(*loan)); !published) {
      ++dropped_;
      log().warn("result {} not pushed: {}", sequence, published.error().message());
      return;
    }
    ++frames_;
    add(t);
  }

  void add(const StageTimes& t) {
    sum_.deinterleave += t.deinterleave;
    sum_.demosaic += t.demosaic;
    sum_.gray += t.gray;
    sum_.rectify += t.rectify;
    sum_.features += t.features;
    sum_.matching += t.matching;
    sum_.speckle += t.speckle;
    sum_.total += t.total;
  }

  struct Sums {
    double deinterleave = 0, demosaic = 0, gray = 0, rectify = 0, features = 0, matching = 0, speckle = 0, total = 0;
  };

  icom::Puller<icom::Frame> in_;
  icom::Pusher<icom::Frame> out_;
  bool stop_on_error_;
  bool demosaic_;
  bool lightness_;
  int left_camera_, right_camera_;
  std::string bayer_override_;
  std::vector<int> byte_map_;
  std::unique_ptr<Matcher> matcher_;
  CensusMatcher* census_ = nullptr;
  std::optional<Rectifier> rectifier_;
  std::array<cv::Mat, 3> cameras_;
  std::array<cv::Mat, 2> gray_;
  cv::Mat rectified_right_;
  cv::Size prepared_;
  std::uint64_t frames_ = 0;
  std::uint64_t dropped_ = 0;
  Sums sum_;
};

}  // namespace stereo::pipeline

COMPAGE_COMPONENT(stereo, stereo::pipeline::StereoDriver,
                  "the stereo chain (deinterleave, demosaic, gray, rectify, match) on pulled frames")
