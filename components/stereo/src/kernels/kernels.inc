// One ISA's translation unit: the kernels of every stage, compiled once per ISA into namespace
// stereo::detail::STEREO_KERNEL_NAMESPACE (kernels_<isa>.cpp define it, then include this file
// with their own compiler flags). Plain loops are left to the auto-vectoriser (the file's -m
// flags pick the instruction set); the census matcher and the remap use intrinsics, the matcher
// through the Lanes and Bytes traits (simd.inc), and the scalar build runs the very same
// algorithm on one-lane "vectors", so every path computes bit-identical results.
//
// The stages are included into one anonymous namespace, in this order (each uses only what
// the files before it define), so that inlining and code generation are those of one file.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "kernels/kernels.hpp"

namespace stereo::detail::STEREO_KERNEL_NAMESPACE {
namespace {

#include "kernels/simd.inc"
#include "kernels/demosaic.inc"
#include "kernels/features.inc"
#include "kernels/remap.inc"
#include "kernels/census/cost.inc"
#include "kernels/census/wta.inc"
#include "kernels/census/finish.inc"
#include "kernels/census/scratch.inc"
#include "kernels/census/band_pixels.inc"
#include "kernels/census/band_pairs.inc"
#include "kernels/census/band.inc"

}  // namespace

const KernelTable table{gray_lightness_rows, bgr_rows, feature_rows, remap_rows, census_band};

}  // namespace stereo::detail::STEREO_KERNEL_NAMESPACE
