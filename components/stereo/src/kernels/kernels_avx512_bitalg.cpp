// The kernels for Isa::avx512_bitalg: kernels.inc compiled with this file's flags (CMakeLists.txt).
#define STEREO_KERNEL_NAMESPACE avx512_bitalg
#include "kernels/kernels.inc"
