# stereo_core: the pixel-processing library of the stereo pipeline (issue 4). The compage
# components wrap it; it depends only on OpenCV.
#
# Runtime dispatch: the kernels are compiled three times from the same sources, once plain
# (the scalar reference path), once with AVX2 and once with AVX-512 BW/VL, each in its own
# translation unit with its own flags. Nothing else is built with ISA flags, so the library
# runs on any x86-64 CPU and picks the best path at run time (stereo::Isa).
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs)
find_package(Threads REQUIRED)

add_library(stereo_core STATIC
  src/isa.cpp
  src/image_io.cpp
  src/thread_pool.cpp
  src/deinterleave.cpp
  src/demosaic.cpp
  src/remap_table.cpp
  src/stereo_calibration.cpp
  src/rectifier.cpp
  src/features.cpp
  src/matcher.cpp
  src/census_matcher.cpp
  src/opencv_bm_matcher.cpp
  src/opencv_sgbm_matcher.cpp
  src/evaluation.cpp
  src/synthetic_scene.cpp
  src/kernels/kernels_scalar.cpp
  src/kernels/kernels_avx2.cpp
  src/kernels/kernels_avx512.cpp
  src/kernels/kernels_avx512_bitalg.cpp)
add_library(stereo::core ALIAS stereo_core)
set_target_properties(stereo_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(stereo_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(stereo_core PUBLIC ${OpenCV_LIBS} PRIVATE Threads::Threads)
target_include_directories(stereo_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
if(COMMAND compage_target_warnings)
  compage_target_warnings(stereo_core)
endif()
# The row kernels are plain loops written for the auto-vectoriser; -O3 lets it work on them in
# RelWithDebInfo too (gcc's -O2 only vectorises very cheap loops).
target_compile_options(stereo_core PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
set_source_files_properties(src/kernels/kernels_avx2.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-mbmi;-mbmi2;-mpopcnt")
# -Wno-(maybe-)uninitialized: gcc 12 warns inside its own avx512fintrin.h (the self-initialised
# _mm256/_mm512_undefined_* operands of extract/shuffle intrinsics). The scalar build of the same
# kernels.inc keeps both warnings.
set_source_files_properties(src/kernels/kernels_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-mbmi;-mbmi2;-mpopcnt;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mprefer-vector-width=512;-Wno-maybe-uninitialized;-Wno-uninitialized")
set_source_files_properties(src/kernels/kernels_avx512_bitalg.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-mbmi;-mbmi2;-mpopcnt;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512bitalg;-mavx512vpopcntdq;-mavx512vbmi;-mprefer-vector-width=512;-Wno-maybe-uninitialized;-Wno-uninitialized")
add_subdirectory(plugin)
add_subdirectory(tools)
