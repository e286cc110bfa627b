#include "stereo/features.hpp"

#include "kernels/kernels.hpp"
#include "stereo/thread_pool.hpp"

namespace stereo {

void FeatureImage::resize(int w, int h) {
  width = w;
  height = h;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  intensity.resize(n);
  gradient_x.resize(n);
  gradient_y.resize(n);
  census.resize(n);
}

void compute_features(ConstGrayView gray, FeatureImage& out, Isa isa, ThreadPool* pool) {
  if (gray.empty()) throw Error("compute_features: empty image");
  out.resize(gray.width, gray.height);
  const auto& k = detail::kernel_table(resolve_isa(isa));
  const int bands = pool ? pool->threads() : 1;
  auto band = [&](int i) {
    const auto [y0, y1] = band_range(gray.height, bands, i);
    k.feature_rows(gray, out, y0, y1);
  };
  if (pool) pool->parallel_for(bands, band);
  else band(0);
}

}  // namespace stereo
