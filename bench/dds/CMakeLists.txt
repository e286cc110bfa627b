# bench_dds: icom over Cyclone DDS next to Cyclone's ddsperf (Debian cyclonedds-tools).
add_executable(bench_dds dds_bench.cpp)
target_link_libraries(bench_dds PRIVATE icom::icom)
compage_target_warnings(bench_dds)
