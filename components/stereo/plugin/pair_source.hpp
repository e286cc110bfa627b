#pragma once
/// @file pair_source.hpp
/// @brief Where the acquisition component gets its stereo pairs: the PairSource interface
/// and the factories of its implementations (one per file: file_source.cpp, ...).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <icom/frame.hpp>

#include "stereo/demosaic.hpp"
#include "stereo_frames.hpp"

namespace stereo::pipeline {

/// @brief The fixed shape of every frame a source produces (set at construction).
struct FrameGeometry {
  int width = 0;            ///< of one image (one camera)
  int height = 0;
  std::uint32_t stride = 0; ///< bytes of one row of one image (raw: of one interleaved row)
  icom::PixelFormat pixel_format = icom::PixelFormat::unknown;
  std::uint64_t user_tag = 0;
  std::size_t payload_size = 0;
};

/// @brief What the pair frames contain.
enum class PairFormat { gray, bgr, bayer };
PairFormat parse_pair_format(const std::string& name);

/// @brief A producer of stereo frames, written in place into a loaned payload.
/// @note Not thread-safe: the acquisition instance's thread owns it.
class PairSource {
 public:
  virtual ~PairSource() = default;
  virtual const FrameGeometry& geometry() const = 0;
  /// @brief One line for the log ("files: 14 pairs from ...").
  virtual std::string describe() const = 0;
  /// @brief Writes the next frame into `payload` (geometry().payload_size bytes).
  /// @return false when the source is exhausted (nothing written).
  /// @throws stereo::Error for a bad frame (naming the file), after which the source moves on.
  virtual bool fill(std::span<std::byte> payload) = 0;
};

/// @brief Left/right image files, decoded straight into the payload.
/// @throws stereo::Error (naming the file) for a missing, unreadable or corrupt first pair,
/// left/right lists of different lengths or sizes, or an empty list.
std::unique_ptr<PairSource> make_file_source(std::vector<std::filesystem::path> left,
                                             std::vector<std::filesystem::path> right, bool loop, PairFormat format,
                                             BayerPattern pattern);

/// @brief A side-by-side stereo camera or video file through cv::VideoCapture.
std::unique_ptr<PairSource> make_video_source(const std::string& device, bool loop, PairFormat format,
                                              BayerPattern pattern);

/// @brief Options of the synthetic random-dot scene.
struct SyntheticOptions {
  int width = 640;
  int height = 480;
  int min_disparity = 4;   ///< background plane
  int max_disparity = 40;  ///< the nearest plane
  std::uint32_t seed = 1;
  std::filesystem::path ground_truth;  ///< "" or where to write the exact disparity (KITTI PNG)
};
/// @brief The same exactly known scene in every frame.
std::unique_ptr<PairSource> make_synthetic_source(const SyntheticOptions& options, PairFormat format,
                                                  BayerPattern pattern);

/// @brief Bumblebee-style raw frames made from the pairs of `sensors` (a gray8 or bgr8 pair
/// source): each sensor image Bayer-mosaiced (unless `bayer` is false) and the 2 or 3
/// cameras byte-interleaved with `byte_map` (byte i of a group = camera byte_map[i]). The
/// third camera, when there is one, repeats the left image.
std::unique_ptr<PairSource> make_raw_source(std::unique_ptr<PairSource> sensors, int cameras,
                                            std::vector<int> byte_map, bool bayer, BayerPattern pattern);

/// @brief Raw frames recorded from a Bumblebee-style camera: each file one 8-bit single-channel
/// image (PGM, PNG, ...) `cameras` × width bytes wide, the sensors byte-interleaved as the camera
/// sent them (the stereo component's byte_map and bayer_pattern undo it).
/// @throws stereo::Error naming the file: missing, unreadable, not 8-bit single-channel, or a
/// width that is not a multiple of `cameras`; later frames of another size fail on their own.
std::unique_ptr<PairSource> make_recorded_raw_source(std::vector<std::filesystem::path> files, bool loop, int cameras,
                                                     bool bayer, BayerPattern pattern);

/// @brief Expands glob patterns and plain names in order (a pattern matching nothing is an
/// error naming it; a plain name is kept as is so the missing file is reported by name).
std::vector<std::filesystem::path> expand_file_list(const std::vector<std::string>& patterns);

/// @brief The icom pixel format of a pair frame.
icom::PixelFormat pair_pixel_format(PairFormat format, BayerPattern pattern);

}  // namespace stereo::pipeline
