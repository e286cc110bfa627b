# bench_iceoryx: the Eclipse iceoryx side of the icom comparison (one-way latency between two
# processes, WaitSet and busy polling). Optional: skipped when iceoryx's CMake package is missing
# (Debian: libiceoryx-posh-dev; the run also needs iox-roudi from the package `iceoryx`).
find_package(iceoryx_posh CONFIG QUIET)
if(NOT iceoryx_posh_FOUND)
  message(STATUS "bench_iceoryx: iceoryx_posh CMake package not found, skipped")
  return()
endif()
find_package(Threads REQUIRED)

# The RouDi daemon the benchmark starts; found at run time on PATH when not found here.
find_program(BENCH_IOX_ROUDI_EXECUTABLE iox-roudi)
if(BENCH_IOX_ROUDI_EXECUTABLE)
  set(_bench_iox_roudi "${BENCH_IOX_ROUDI_EXECUTABLE}")
else()
  set(_bench_iox_roudi "iox-roudi")
  message(STATUS "bench_iceoryx: iox-roudi not found now (apt-get install iceoryx); looked up on PATH at run time")
endif()

add_executable(bench_iceoryx iceoryx_bench.cpp)
# iceoryx's include directory comes from an imported target, hence -isystem: its warnings stay out.
target_link_libraries(bench_iceoryx PRIVATE iceoryx_posh::iceoryx_posh Threads::Threads)
target_compile_definitions(bench_iceoryx PRIVATE BENCH_IOX_ROUDI_DEFAULT="${_bench_iox_roudi}")
if(COMMAND compage_target_warnings)
  compage_target_warnings(bench_iceoryx)
else()
  target_compile_options(bench_iceoryx PRIVATE -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wno-sign-conversion)
endif()
