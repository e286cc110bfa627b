# bench_dds: icom over Cyclone DDS next to Cyclone's ddsperf (Debian cyclonedds-tools).
add_executable(bench_dds dds_bench.cpp)
target_link_libraries(bench_dds PRIVATE icom::icom bench_floors)
compage_target_warnings(bench_dds)

# bench_transports: one writer/reader pair through icom::Domain, only `transport` switched
# (inproc, shm, dds); latency and throughput in one table (docs/benchmarks.md).
add_executable(bench_transports transport_bench.cpp)
target_link_libraries(bench_transports PRIVATE icom::icom)
compage_target_warnings(bench_transports)
