// The kernels for Isa::avx2: kernels.inc compiled with this file's flags (CMakeLists.txt).
#define STEREO_KERNEL_NAMESPACE avx2
#include "kernels/kernels.inc"
