#include "stereo/demosaic.hpp"

#include <algorithm>
#include <cctype>
#include <string>

#include <opencv2/imgproc.hpp>

#include "kernels/kernels.hpp"
#include "stereo/thread_pool.hpp"

namespace stereo {
namespace {

void check(ConstGrayView bayer, cv::Size out) {
  if (bayer.width < 2 || bayer.height < 2) {
    throw Error("demosaic: the Bayer image must be at least 2x2, got " + std::to_string(bayer.width) + "x" +
                std::to_string(bayer.height));
  }
  if (out.width != bayer.width || out.height != bayer.height) {
    throw Error("demosaic: output is " + std::to_string(out.width) + "x" + std::to_string(out.height) +
                " but the Bayer image is " + std::to_string(bayer.width) + "x" + std::to_string(bayer.height));
  }
}

template <typename Rows>
void run_bands(int height, ThreadPool* pool, Rows&& rows) {
  const int bands = pool ? pool->threads() : 1;
  auto band = [&](int i) {
    const auto [y0, y1] = band_range(height, bands, i);
    rows(y0, y1);
  };
  if (pool) pool->parallel_for(bands, band);
  else band(0);
}

}  // namespace

BayerPattern parse_bayer_pattern(std::string_view name) {
  std::string lower(name);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (BayerPattern p : {BayerPattern::rggb, BayerPattern::bggr, BayerPattern::grbg, BayerPattern::gbrg}) {
    if (lower == to_string(p)) return p;
  }
  throw Error("bayer_pattern: unknown value '" + std::string(name) + "' (rggb, bggr, grbg, gbrg)");
}

std::string_view to_string(BayerPattern pattern) {
  switch (pattern) {
    case BayerPattern::rggb: return "rggb";
    case BayerPattern::bggr: return "bggr";
    case BayerPattern::grbg: return "grbg";
    case BayerPattern::gbrg: return "gbrg";
  }
  return "?";
}

int opencv_bayer_to_bgr_code(BayerPattern pattern) {
  switch (pattern) {
    case BayerPattern::rggb: return cv::COLOR_BayerBG2BGR;
    case BayerPattern::bggr: return cv::COLOR_BayerRG2BGR;
    case BayerPattern::grbg: return cv::COLOR_BayerGB2BGR;
    case BayerPattern::gbrg: return cv::COLOR_BayerGR2BGR;
  }
  return cv::COLOR_BayerBG2BGR;
}

void demosaic_bilinear(ConstGrayView bayer, BayerPattern pattern, BgrView bgr, Isa isa, ThreadPool* pool) {
  check(bayer, bgr.size());
  const auto& k = detail::kernel_table(resolve_isa(isa));
  run_bands(bayer.height, pool, [&](int y0, int y1) { k.bgr_rows(bayer, pattern, bgr, y0, y1); });
}

void demosaic_gray_lightness(ConstGrayView bayer, BayerPattern pattern, GrayView gray, Isa isa, ThreadPool* pool) {
  check(bayer, gray.size());
  const auto& k = detail::kernel_table(resolve_isa(isa));
  run_bands(bayer.height, pool, [&](int y0, int y1) { k.gray_lightness_rows(bayer, pattern, gray, y0, y1); });
}

void demosaic_bilinear(const cv::Mat& bayer, BayerPattern pattern, cv::Mat& bgr, Isa isa, ThreadPool* pool) {
  const auto in = view<const std::uint8_t>(bayer, "demosaic input");
  bgr.create(bayer.size(), CV_8UC3);
  demosaic_bilinear(in, pattern, view<Bgr8>(bgr), isa, pool);
}

void demosaic_gray_lightness(const cv::Mat& bayer, BayerPattern pattern, cv::Mat& gray, Isa isa, ThreadPool* pool) {
  const auto in = view<const std::uint8_t>(bayer, "demosaic input");
  gray.create(bayer.size(), CV_8UC1);
  demosaic_gray_lightness(in, pattern, view<std::uint8_t>(gray), isa, pool);
}

cv::Mat mosaic_bayer(const cv::Mat& bgr, BayerPattern pattern) {
  if (bgr.type() != CV_8UC3) throw Error("mosaic_bayer: expected a CV_8UC3 image, got " + cv::typeToString(bgr.type()));
  // Channel (B=0, G=1, R=2) at (x & 1, y & 1) for each pattern, rows first.
  static constexpr int kChannel[4][2][2] = {{{2, 1}, {1, 0}}, {{0, 1}, {1, 2}}, {{1, 2}, {0, 1}}, {{1, 0}, {2, 1}}};
  cv::Mat out(bgr.size(), CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const auto* in = bgr.ptr<cv::Vec3b>(y);
    auto* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) o[x] = in[x][kChannel[static_cast<int>(pattern)][y & 1][x & 1]];
  }
  return out;
}

}  // namespace stereo
