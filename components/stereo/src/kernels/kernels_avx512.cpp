// The kernels for Isa::avx512: kernels.inc compiled with this file's flags (CMakeLists.txt).
#define STEREO_KERNEL_NAMESPACE avx512
#include "kernels/kernels.inc"
