#include "stereo/image_io.hpp"

#include <opencv2/imgcodecs.hpp>

#include "stereo/error.hpp"

namespace stereo {

cv::Mat read_image(const std::filesystem::path& path, int flags) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error("image '" + path.string() + "': no such file");
  cv::Mat m;
  try {
    m = cv::imread(path.string(), flags);
  } catch (const cv::Exception& e) {
    throw Error("image '" + path.string() + "': cannot decode it (" + e.msg + ")");
  }
  if (m.empty()) throw Error("image '" + path.string() + "': cannot decode it (corrupt or not an image)");
  return m;
}

}  // namespace stereo
