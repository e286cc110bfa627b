// Helpers shared by the pair sources: file lists, formats.

#include "pair_source.hpp"

#include <glob.h>

#include <algorithm>

#include "stereo/error.hpp"

namespace stereo::pipeline {

PairFormat parse_pair_format(const std::string& name) {
  if (name == "gray") return PairFormat::gray;
  if (name == "bgr") return PairFormat::bgr;
  if (name == "bayer") return PairFormat::bayer;
  throw Error("format '" + name + "': expected gray, bgr or bayer");
}

icom::PixelFormat pair_pixel_format(PairFormat format, BayerPattern pattern) {
  switch (format) {
    case PairFormat::gray: return icom::PixelFormat::gray8;
    case PairFormat::bgr: return icom::PixelFormat::bgr8;
    case PairFormat::bayer:
      switch (pattern) {
        case BayerPattern::rggb: return icom::PixelFormat::bayer_rggb8;
        case BayerPattern::bggr: return icom::PixelFormat::bayer_bggr8;
        case BayerPattern::grbg: return icom::PixelFormat::bayer_grbg8;
        case BayerPattern::gbrg: return icom::PixelFormat::bayer_gbrg8;
      }
  }
  return icom::PixelFormat::unknown;
}

std::vector<std::filesystem::path> expand_file_list(const std::vector<std::string>& patterns) {
  std::vector<std::filesystem::path> files;
  for (const auto& pattern : patterns) {
    if (pattern.find_first_of("*?[") == std::string::npos) {
      files.emplace_back(pattern);
      continue;
    }
    glob_t matches{};
    const int rc = ::glob(pattern.c_str(), 0, nullptr, &matches);
    if (rc != 0) {
      ::globfree(&matches);
      throw Error("file pattern '" + pattern + "' matches no file");
    }
    // glob sorts its matches, so numbered sequences (left01, left02, ...) come in order.
    for (std::size_t i = 0; i < matches.gl_pathc; ++i) files.emplace_back(matches.gl_pathv[i]);
    ::globfree(&matches);
  }
  return files;
}

}  // namespace stereo::pipeline
