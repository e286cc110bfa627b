# Benchmark programs (COMPAGE_BUILD_BENCHMARKS). They print the floor measured in the same run
# next to each figure; results and the commands that made them are in docs/benchmarks.md.
add_executable(bench_loop_jitter loop_jitter.cpp)
target_link_libraries(bench_loop_jitter PRIVATE compage::compage)
compage_target_warnings(bench_loop_jitter)

add_library(bench_floors STATIC handoff_floor.cpp)
target_include_directories(bench_floors PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bench_floors PUBLIC Threads::Threads)
compage_target_warnings(bench_floors)

add_executable(bench_icom icom_latency.cpp)
target_link_libraries(bench_icom PRIVATE icom::icom bench_floors fmt::fmt)
compage_target_warnings(bench_icom)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/iceoryx/CMakeLists.txt)
  add_subdirectory(iceoryx)   # the iceoryx peer, built when Debian's iceoryx is installed
endif()
if(TARGET stereo_core)
  add_subdirectory(stereo)
endif()
add_subdirectory(dds)
add_subdirectory(compage)   # start-up, shutdown and restart of systems (bench_compage)
