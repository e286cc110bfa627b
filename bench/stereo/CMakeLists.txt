# bench_stereo: per-stage and end-to-end times of the census pipeline next to cv::StereoBM and
# cv::StereoSGBM measured in the same run, and the Aloe evaluation of all three backends.
add_executable(bench_stereo bench_stereo.cpp)
target_link_libraries(bench_stereo PRIVATE stereo::core)
target_compile_definitions(bench_stereo PRIVATE STEREO_BENCH_DATA="/usr/share/doc/opencv-doc/examples/data")
compage_target_warnings(bench_stereo)
