#include "stereo/deinterleave.hpp"

#include <algorithm>
#include <string>

namespace stereo {
namespace {

void check_mapping(std::span<const int> map, std::size_t cameras) {
  const std::size_t n = map.size();
  if (n != 2 && n != 3) {
    throw Error("byte_to_camera: expected 2 or 3 entries (one per camera), got " + std::to_string(n));
  }
  if (cameras != n) {
    throw Error("byte_to_camera has " + std::to_string(n) + " entries but " + std::to_string(cameras) +
                " camera images were given");
  }
  std::vector<bool> seen(n, false);
  for (int c : map) {
    if (c < 0 || static_cast<std::size_t>(c) >= n || seen[static_cast<std::size_t>(c)]) {
      throw Error("byte_to_camera: not a permutation of 0.." + std::to_string(n - 1));
    }
    seen[static_cast<std::size_t>(c)] = true;
  }
}

template <int N>
void split_rows(ConstGrayView raw, const int* map, const GrayView* cams) {
  for (int y = 0; y < raw.height; ++y) {
    const std::uint8_t* in = raw.row(y);
    std::uint8_t* out[N];
    for (int i = 0; i < N; ++i) out[i] = cams[map[i]].row(y);
    const int w = cams[0].width;
    for (int x = 0; x < w; ++x) {
      for (int i = 0; i < N; ++i) out[i][x] = in[N * x + i];
    }
  }
}

template <int N>
void merge_rows(const ConstGrayView* cams, const int* map, GrayView raw) {
  for (int y = 0; y < raw.height; ++y) {
    std::uint8_t* out = raw.row(y);
    const std::uint8_t* in[N];
    for (int i = 0; i < N; ++i) in[i] = cams[map[i]].row(y);
    const int w = cams[0].width;
    for (int x = 0; x < w; ++x) {
      for (int i = 0; i < N; ++i) out[N * x + i] = in[i][x];
    }
  }
}

template <typename View>
void check_sizes(int raw_width, int raw_height, std::span<const View> cams) {
  const int n = static_cast<int>(cams.size());
  for (const auto& c : cams) {
    if (c.width != cams[0].width || c.height != cams[0].height || c.empty()) {
      throw Error("deinterleave: the camera images must be non-empty and of equal size");
    }
  }
  if (raw_width != n * cams[0].width || raw_height != cams[0].height) {
    throw Error("deinterleave: a raw image of " + std::to_string(raw_width) + "x" + std::to_string(raw_height) +
                " bytes does not hold " + std::to_string(n) + " images of " + std::to_string(cams[0].width) + "x" +
                std::to_string(cams[0].height));
  }
}

}  // namespace

void deinterleave(ConstGrayView raw, std::span<const int> byte_to_camera, std::span<const GrayView> cameras) {
  check_mapping(byte_to_camera, cameras.size());
  check_sizes(raw.width, raw.height, cameras);
  if (cameras.size() == 2) split_rows<2>(raw, byte_to_camera.data(), cameras.data());
  else split_rows<3>(raw, byte_to_camera.data(), cameras.data());
}

void interleave(std::span<const ConstGrayView> cameras, std::span<const int> byte_to_camera, GrayView raw) {
  check_mapping(byte_to_camera, cameras.size());
  check_sizes(raw.width, raw.height, cameras);
  if (cameras.size() == 2) merge_rows<2>(cameras.data(), byte_to_camera.data(), raw);
  else merge_rows<3>(cameras.data(), byte_to_camera.data(), raw);
}

std::vector<cv::Mat> deinterleave(const cv::Mat& raw, std::span<const int> byte_to_camera) {
  const int n = static_cast<int>(byte_to_camera.size());
  if (raw.empty() || raw.depth() != CV_8U || (raw.channels() != 1 && raw.channels() != n)) {
    throw Error("deinterleave: raw image must be CV_8UC1 or CV_8UC" + std::to_string(n) + ", got " +
                cv::typeToString(raw.type()));
  }
  const int bytes = raw.cols * raw.channels();
  if (n != 2 && n != 3) check_mapping(byte_to_camera, 0);
  if (bytes % n != 0) {
    throw Error("deinterleave: raw row of " + std::to_string(bytes) + " bytes is not a multiple of " + std::to_string(n));
  }
  ConstGrayView rv{raw.data, bytes, raw.rows, static_cast<std::ptrdiff_t>(raw.step[0])};
  std::vector<cv::Mat> out(static_cast<std::size_t>(n));
  std::vector<GrayView> views;
  for (auto& m : out) {
    m.create(raw.rows, bytes / n, CV_8UC1);
    views.push_back(view<std::uint8_t>(m));
  }
  deinterleave(rv, byte_to_camera, views);
  return out;
}

cv::Mat interleave(std::span<const cv::Mat> cameras, std::span<const int> byte_to_camera) {
  if (cameras.empty()) throw Error("interleave: no camera images");
  std::vector<ConstGrayView> views;
  for (const auto& m : cameras) views.push_back(view<const std::uint8_t>(m, "interleave camera image"));
  cv::Mat raw(cameras[0].rows, cameras[0].cols * static_cast<int>(cameras.size()), CV_8UC1);
  interleave(views, byte_to_camera, view<std::uint8_t>(raw));
  return raw;
}

}  // namespace stereo
