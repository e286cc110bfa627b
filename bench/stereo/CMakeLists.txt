# bench_stereo: per-stage and end-to-end times of the census pipeline next to cv::StereoBM and
# cv::StereoSGBM measured in the same run, and the Aloe evaluation of all three backends.
add_executable(bench_stereo bench_stereo.cpp)
target_link_libraries(bench_stereo PRIVATE stereo::core)
target_compile_definitions(bench_stereo PRIVATE STEREO_BENCH_DATA="/usr/share/doc/opencv-doc/examples/data")
compage_target_warnings(bench_stereo)

# bench_matcher: the census matcher alone, repeated (minimum / quartile / median); public API
# only, so ab_matcher.sh builds it against another commit's stereo_core for before/after runs.
add_executable(bench_matcher bench_matcher.cpp)
target_link_libraries(bench_matcher PRIVATE stereo::core)
compage_target_warnings(bench_matcher)

# bench_pipeline.sh: the stereo system through compage (throughput and latency with the stages
# overlapping). Not a timed test: the smoke test only checks that the benchmark runs end to end
# (3 frames per variant) and reports a rate, so the command in docs/benchmarks.md keeps working.
if(COMPAGE_BUILD_TESTS AND TARGET compage_cli)
  add_test(NAME bench_pipeline_smoke COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_pipeline.sh ${CMAKE_BINARY_DIR} 3)
  set_tests_properties(bench_pipeline_smoke PROPERTIES
    TIMEOUT 300 LABELS bench
    PASS_REGULAR_EXPRESSION "\\| B: two replicas, 1 thread each \\| 100 \\| 3 \\| [0-9.]+ \\|.*\\| C: one instance")
endif()
