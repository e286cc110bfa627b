// transfer: receives result frames from the stereo replicas, restores their order, forwards
// them on an output topic (for a remote viewer) and writes what people look at.

#include <time.h>

#include <algorithm>
#include <fstream>
#include <set>

#include <compage/component.hpp>
#include <compage/statistics.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "disparity_image.hpp"
#include "reorder_buffer.hpp"
#include "ros_messages.hpp"
#include "stereo/error.hpp"
#include "stereo/stereo_calibration.hpp"
#include "stereo_frames.hpp"

namespace stereo::pipeline {

/// @brief The transfer component (free-running).
/// @note compage runs it in one thread; not used concurrently.
class Transfer : public compage::Component {
 public:
  static compage::Schema parameters() {
    using compage::Parameter;
    return {
        Parameter::string("output_dir", "out", "folder of the written files (created)"),
        Parameter::strings("write", {"color", "kitti", "ply", "preview"},
                           "files per written frame: color, kitti, ply, preview (empty = none)"),
        Parameter::integer("every", 1, "write frames 1, 1+N, 1+2N, ...; 0 = only the last one, at shutdown")
            .min(0),
        Parameter::integer("expect", 0, "stop the system after this many frames; 0 = no limit").min(0),
        Parameter::integer("reorder_depth", 4,
                           "frames held to restore the order (the topic's max_held must be larger)")
            .range(1, 256),
        Parameter::duration("reorder_timeout", std::chrono::milliseconds(500),
                            "how long a missing frame is waited for before it is given up")
            .min(0),
        Parameter::boolean(
            "forward", true,
            "publish the ordered results on out.results (a ros2 topic: the disparity alone, mono16)"),
        Parameter::string(
            "calibration", "",
            "reprojection Q from this calibration file (default: the frame's, else focal_px/baseline)"),
        Parameter::real("focal_px", 1000, "focal length in pixels without a calibration").min(1e-6),
        Parameter::real("baseline", 0.1, "baseline without a calibration (unit of the point cloud)")
            .min(1e-9),
        Parameter::real("max_depth", 0, "point cloud: leave out points farther than this; 0 = keep all")
            .min(0),
        Parameter::real("color_max", 0,
                        "disparity shown as the top colour; 0 = min + num disparities of the frame")
            .min(0),
        Parameter::string(
            "frame_id", "camera_left_optical",
            "header frame_id of out.image, out.camera_info, out.disparity_image and out.points"),
        Parameter::string("frames_csv", "",
                          "append one line per frame (sequence, replica, latency, stage times) to this file"),
    };
  }
  static compage::Ports ports() {
    return {
        compage::Port::puller<icom::Frame>("disparity", "result frames of the stereo replicas"),
        compage::Port::publisher<icom::Frame>("results", "result frames in sequence order"),
        // Published only while they have readers: unwired (or unread), they cost nothing.
        compage::Port::publisher<sensor_msgs::msg::Image>("image", "the rectified left image (mono8)"),
        compage::Port::publisher<sensor_msgs::msg::CameraInfo>("camera_info", "the rectified left camera"),
        compage::Port::publisher<stereo_msgs::msg::DisparityImage>("disparity_image",
                                                                   "the disparity in pixels (32FC1)"),
        compage::Port::publisher<sensor_msgs::msg::PointCloud2>("points",
                                                                "the reprojected points (x y z rgb)")};
  }

  explicit Transfer(compage::Context& ctx)
      : Component(ctx),
        in_(ctx.puller<icom::Frame>("disparity")),
        out_(ctx.publisher<icom::Frame>("results")),
        image_out_(ctx.publisher<sensor_msgs::msg::Image>("image")),
        camera_info_out_(ctx.publisher<sensor_msgs::msg::CameraInfo>("camera_info")),
        disparity_out_(ctx.publisher<stereo_msgs::msg::DisparityImage>("disparity_image")),
        points_out_(ctx.publisher<sensor_msgs::msg::PointCloud2>("points")),
        frame_id_(param<std::string>("frame_id")),
        output_dir_(param<std::string>("output_dir")),
        every_(param<std::uint64_t>("every")),
        expect_(param<std::uint64_t>("expect")),
        forward_(param<bool>("forward")),
        ros2_(out_.options().ros2),
        focal_px_(param<double>("focal_px")),
        baseline_(param<double>("baseline")),
        max_depth_(param<double>("max_depth")),
        color_max_(param<double>("color_max")),
        buffer_(param<std::size_t>("reorder_depth"), param<std::chrono::nanoseconds>("reorder_timeout")) {
    static const std::set<std::string> kinds = {"color", "kitti", "ply", "preview"};
    for (const auto& w : param<compage::StringList>("write")) {
      if (kinds.count(w) == 0) throw Error("write: unknown output '" + w + "' (known: color, kitti, ply, preview)");
      write_.insert(w);
    }
    if (!write_.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(output_dir_, ec);
      if (ec) throw Error("output_dir '" + output_dir_.string() + "': cannot create it (" + ec.message() + ")");
    }
    if (const auto file = param<std::string>("calibration"); !file.empty()) {
      const auto calibration = StereoCalibration::load(file);
      for (int i = 0; i < 16; ++i) q_file_(i / 4, i % 4) = calibration.Q.at<double>(i / 4, i % 4);
      have_q_file_ = true;
    }
    if (const auto csv = param<std::string>("frames_csv"); !csv.empty()) {
      csv_.open(csv, std::ios::app);
      if (!csv_) throw Error("frames_csv '" + csv + "': cannot open it");
      csv_ << "sequence,replica,latency_ms,deinterleave_ms,demosaic_ms,gray_ms,rectify_ms,features_ms,matching_ms,"
              "speckle_ms,stereo_total_ms\n";
    }
  }

  ~Transfer() override { report(); }

  void run() override {
    while (!stop_requested()) {
      auto wait = std::chrono::milliseconds(200);
      if (const auto deadline = buffer_.deadline()) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(*deadline - Clock::now());
        wait = std::clamp(left + std::chrono::milliseconds(1), std::chrono::milliseconds(1), wait);
      }
      if (auto sample = in_.receive(wait)) {
        auto iteration = context().measure_iteration();
        const std::uint64_t sequence = sample->header().sequence;
        if (!buffer_.push(sequence, std::move(*sample))) {
          log().warn("result {} arrived after the frames behind it were delivered: dropped", sequence);
        }
      }
      while (auto item = buffer_.pop()) deliver(item->second);
      if (expect_ != 0 && delivered_ >= expect_) {
        log().info("delivered the {} frame(s) expected: stopping the system", expect_);
        context().request_system_stop();
        break;
      }
    }
    while (auto item = buffer_.pop_any()) deliver(item->second);  // in order, whatever the gaps
    if (every_ == 0 && !last_disparity_.empty()) write_files(last_sequence_, last_disparity_, last_left_, last_q_, last_range_);
  }

 private:
  using Clock = std::chrono::steady_clock;

  static std::int64_t clock_ns(clockid_t clock) {
    timespec ts{};
    ::clock_gettime(clock, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  }
  static std::int64_t monotonic_ns() { return clock_ns(CLOCK_MONOTONIC); }
  // The acquisition time (CLOCK_MONOTONIC) on the wall clock (CLOCK_REALTIME), what ROS 2
  // stamps mean, not the time since boot.
  static std::int64_t realtime_of(std::int64_t monotonic) {
    return clock_ns(CLOCK_REALTIME) - (monotonic_ns() - monotonic);
  }

  // A ROS 2 image topic carries one image per message, as ROS 2 tools read it: the disparity
  // rows alone (mono16, KITTI scale d * 256, 0 = invalid; no result header, no left rows),
  // stamped with the acquisition time on the wall clock (CLOCK_REALTIME, what ROS 2 stamps
  // mean), not CLOCK_MONOTONIC, which is the time since boot.
  icom::Result<void> publish_ros_image(const icom::FrameHeader& h,
                                       const ResultLayout<const std::byte>& layout) {
    icom::FrameHeader image = h;
    image.stride = h.width * 2;
    image.pixel_format = icom::PixelFormat::gray16;
    image.timestamp_ns = realtime_of(h.timestamp_ns);
    const auto* rows = reinterpret_cast<const std::byte*>(layout.disparity());
    return out_.publish(image, std::span<const std::byte>(rows, std::size_t{image.stride} * h.height));
  }

  void deliver(const icom::FrameSample& sample) {
    const auto& h = sample.header();
    if (!tag_valid(h.user_tag) || tag_kind(h.user_tag) != FrameKind::result) {
      log().error("frame {}: not a result frame, ignored", h.sequence);
      return;
    }
    const int w = static_cast<int>(h.width), ht = static_cast<int>(h.height);
    std::optional<ResultLayout<const std::byte>> layout;
    try {
      layout.emplace(sample.payload(), w, ht);
    } catch (const std::exception& e) {
      log().error("frame {}: {}", h.sequence, e.what());
      return;
    }
    const ResultInfo& info = *layout->info();
    const std::int64_t now = monotonic_ns();
    const std::int64_t latency = now - h.timestamp_ns;
    latency_.add(latency);
    if (delivered_ == 0) first_delivery_ns_ = now;
    last_delivery_ns_ = now;
    ++delivered_;
    add_times(info.times);
    if (csv_) {
      const auto& t = info.times;
      csv_ << fmt::format("{},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f}\n", h.sequence, info.replica,
                          static_cast<double>(latency) / 1e6, t.deinterleave, t.demosaic, t.gray, t.rectify, t.features,
                          t.matching, t.speckle, t.total);
    }
    log().debug("frame {} from replica {}: latency {:.2f} ms", h.sequence, info.replica, static_cast<double>(latency) / 1e6);
    if (forward_) {
      if (auto published = ros2_ ? publish_ros_image(h, *layout) : out_.publish(h, sample.payload());
          !published) {
        log().warn("frame {} not forwarded: {}", h.sequence, published.error().message());
      }
    }
    publish_ros_outputs(h, *layout);
    if (write_.empty()) return;
    // Views of the slot; only written files (or the kept last frame) touch the pixels.
    const cv::Mat disparity(ht, w, CV_16UC1, const_cast<std::uint16_t*>(layout->disparity()));
    const cv::Mat left(ht, w, CV_8UC1, const_cast<std::byte*>(layout->left()));
    const Eigen::Matrix4d q = reprojection(info, {w, ht});
    const std::pair<double, double> range{info.min_disparity,
                                          color_max_ > 0 ? color_max_ : info.min_disparity + info.num_disparities};
    if (every_ == 0) {
      disparity.copyTo(last_disparity_);
      left.copyTo(last_left_);
      last_sequence_ = h.sequence;
      last_q_ = q;
      last_range_ = range;
    } else if ((delivered_ - 1) % every_ == 0) {
      write_files(h.sequence, disparity, left, q, range);
    }
  }

  // The typed outputs, each built only while its topic has a reader; one stamp and frame_id.
  void publish_ros_outputs(const icom::FrameHeader& h, const ResultLayout<const std::byte>& layout) {
    const bool image = image_out_.readers() > 0, camera = camera_info_out_.readers() > 0;
    const bool disparity = disparity_out_.readers() > 0, points = points_out_.readers() > 0;
    if (!image && !camera && !disparity && !points) return;
    const int w = static_cast<int>(h.width), ht = static_cast<int>(h.height);
    const ResultInfo& info = *layout.info();
    const auto header = ros_header(realtime_of(h.timestamp_ns), frame_id_);
    const Eigen::Matrix4d q = reprojection(info, {w, ht});
    const auto cam = RectifiedCamera::from_q(q);
    const auto* gray = reinterpret_cast<const std::uint8_t*>(layout.left());
    const auto report = [&](const char* port, const icom::Result<void>& published) {
      if (!published)
        log().warn("frame {}: out.{} not published: {}", h.sequence, port, published.error().message());
    };
    if (image) {
      fill_image(image_msg_, header, gray, w, ht);
      report("image", image_out_.publish(image_msg_));
    }
    if (camera) {
      fill_camera_info(camera_info_msg_, header, w, ht, cam);
      report("camera_info", camera_info_out_.publish(camera_info_msg_));
    }
    if (disparity) {
      const float delta_d = info.delta_d > 0 ? info.delta_d : 1.0f;
      fill_disparity_image(disparity_msg_, header, layout.disparity(), w, ht, info.min_disparity,
                           info.num_disparities, delta_d, cam);
      report("disparity_image", disparity_out_.publish(disparity_msg_));
    }
    if (points) {
      fill_point_cloud(points_msg_, header, layout.disparity(), gray, w, ht, q, max_depth_);
      report("points", points_out_.publish(points_msg_));
    }
  }

  Eigen::Matrix4d reprojection(const ResultInfo& info, cv::Size size) const {
    if (have_q_file_) return q_file_;
    if (info.has_q != 0) return Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(info.q);
    return default_reprojection(size, focal_px_, baseline_);
  }

  void write_files(std::uint64_t sequence, const cv::Mat& disparity, const cv::Mat& left, const Eigen::Matrix4d& q,
                   std::pair<double, double> range) {
    const std::string stem = fmt::format("{:06d}", sequence);
    try {
      cv::Mat color;
      if (write_.count("color") != 0 || write_.count("preview") != 0) color = colorize_disparity(disparity, range.first, range.second);
      if (write_.count("color") != 0) write_image(output_dir_ / ("disparity_color_" + stem + ".png"), color);
      if (write_.count("kitti") != 0) write_image(output_dir_ / ("disparity_" + stem + ".png"), disparity);
      if (write_.count("preview") != 0) write_image(output_dir_ / ("preview_" + stem + ".png"), side_by_side(left, color));
      if (write_.count("ply") != 0) {
        const auto points = write_ply(output_dir_ / ("cloud_" + stem + ".ply"), disparity, left, q, max_depth_);
        log().debug("frame {}: {} points", sequence, points);
      }
      ++written_;
      log().info("frame {}: wrote {} into {}", sequence, fmt::join(write_, ", "), output_dir_.string());
    } catch (const std::exception& e) {
      log().error("frame {}: {}", sequence, e.what());  // a full disk must not stop the pipeline
    }
  }

  void add_times(const StageTimes& t) {
    sum_[0] += t.deinterleave;
    sum_[1] += t.demosaic;
    sum_[2] += t.gray;
    sum_[3] += t.rectify;
    sum_[4] += t.features;
    sum_[5] += t.matching;
    sum_[6] += t.speckle;
    sum_[7] += t.total;
  }

  void report() {
    if (delivered_ == 0) {
      log().info("no result frame received");
      return;
    }
    const auto l = latency_.summary();
    const double n = static_cast<double>(delivered_);
    log().info("{} frame(s) delivered in order ({} reordered, {} given up, {} late), {} written; latency acquisition -> "
               "delivery: mean {:.1f} ms, p50 {:.1f} ms, max {:.1f} ms",
               delivered_, buffer_.reordered(), buffer_.gaps(), buffer_.late(), written_, l.mean_ns / 1e6, l.p50_ns / 1e6,
               l.max_ns / 1e6);
    if (delivered_ > 1 && last_delivery_ns_ > first_delivery_ns_) {
      // Frames per second between the first delivery and the last: the pipeline's rate once it
      // is full (acquisition, processing and transfer overlapping), set-up time left out.
      log().info("throughput {:.2f} frames/s ({} frames delivered in {:.1f} ms after the first)",
                 static_cast<double>(delivered_ - 1) * 1e9 / static_cast<double>(last_delivery_ns_ - first_delivery_ns_),
                 delivered_ - 1, static_cast<double>(last_delivery_ns_ - first_delivery_ns_) / 1e6);
    }
    log().info("stereo stage, mean ms: deinterleave {:.2f}, demosaic {:.2f}, gray {:.2f}, rectify {:.2f}, features {:.2f}, "
               "matching {:.2f}, speckle {:.2f}, total {:.2f}",
               sum_[0] / n, sum_[1] / n, sum_[2] / n, sum_[3] / n, sum_[4] / n, sum_[5] / n, sum_[6] / n, sum_[7] / n);
  }

  icom::Puller<icom::Frame> in_;
  icom::Publisher<icom::Frame> out_;
  icom::Publisher<sensor_msgs::msg::Image> image_out_;
  icom::Publisher<sensor_msgs::msg::CameraInfo> camera_info_out_;
  icom::Publisher<stereo_msgs::msg::DisparityImage> disparity_out_;
  icom::Publisher<sensor_msgs::msg::PointCloud2> points_out_;
  std::string frame_id_;
  // Kept from frame to frame: their buffers are reused.
  sensor_msgs::msg::Image image_msg_;
  sensor_msgs::msg::CameraInfo camera_info_msg_;
  stereo_msgs::msg::DisparityImage disparity_msg_;
  sensor_msgs::msg::PointCloud2 points_msg_;
  std::filesystem::path output_dir_;
  std::set<std::string> write_;
  std::uint64_t every_;
  std::uint64_t expect_;
  bool forward_;
  bool ros2_;  // out.results is a ROS 2 image topic (ros2 = true)
  double focal_px_, baseline_, max_depth_, color_max_;
  bool have_q_file_ = false;
  Eigen::Matrix4d q_file_ = Eigen::Matrix4d::Zero();
  ReorderBuffer<icom::FrameSample> buffer_;
  std::ofstream csv_;
  std::uint64_t delivered_ = 0;
  std::uint64_t written_ = 0;
  compage::DurationHistogram latency_;
  std::int64_t first_delivery_ns_ = 0, last_delivery_ns_ = 0;  // CLOCK_MONOTONIC
  std::array<double, 8> sum_{};
  cv::Mat last_disparity_, last_left_;
  std::uint64_t last_sequence_ = 0;
  Eigen::Matrix4d last_q_ = Eigen::Matrix4d::Zero();
  std::pair<double, double> last_range_{0, 0};
};

}  // namespace stereo::pipeline

COMPAGE_COMPONENT(transfer, stereo::pipeline::Transfer,
                  "orders stereo results, forwards them, writes colour/KITTI disparity, PLY and previews")
