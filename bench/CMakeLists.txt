# Benchmark programs (COMPAGE_BUILD_BENCHMARKS). They print the floor measured in the same run
# next to each figure; results and the commands that made them are in docs/benchmarks.md.
add_executable(bench_loop_jitter loop_jitter.cpp)
target_link_libraries(bench_loop_jitter PRIVATE compage::compage)
compage_target_warnings(bench_loop_jitter)
