// The kernels for Isa::scalar: kernels.inc compiled with this file's flags (CMakeLists.txt).
#define STEREO_KERNEL_NAMESPACE scalar
#include "kernels/kernels.inc"

namespace stereo::detail {
const KernelTable& kernel_table(Isa isa) {
  switch (isa) {
    case Isa::avx2: return avx2::table;
    case Isa::avx512: return avx512::table;
    case Isa::avx512_bitalg: return avx512_bitalg::table;
    default: return scalar::table;
  }
}
}  // namespace stereo::detail
