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

# bench_typed: generated (IDL) types against fixed-size messages of the same size on inproc,
# shm and dds, and against a plain Cyclone C program of the same IDL (bench_typed_cyclone).
icom_add_messages(bench_typed_messages BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/idl
                  FILES idl/bench_msgs/msg/Odometry.idl NO_INSTALL)
add_executable(bench_typed bench_typed.cpp)
target_link_libraries(bench_typed PRIVATE icom::icom bench_typed_messages icom::messages)
compage_target_warnings(bench_typed)

# The C types of the same IDL (idlc's C generator), for the plain Cyclone peer.
find_package(CycloneDDS REQUIRED)
set(_ros_idl ${PROJECT_SOURCE_DIR}/icom/msg)
idlc_generate(TARGET bench_typed_ros_c NO_TYPE_INFO FEATURES case-sensitive DEFAULT_EXTENSIBILITY final
              BASE_DIR ${_ros_idl} INCLUDES ${_ros_idl}
              FILES ${_ros_idl}/builtin_interfaces/msg/Time.idl ${_ros_idl}/std_msgs/msg/Header.idl
                    ${_ros_idl}/geometry_msgs/msg/Point.idl ${_ros_idl}/geometry_msgs/msg/Quaternion.idl
                    ${_ros_idl}/geometry_msgs/msg/Vector3.idl ${_ros_idl}/geometry_msgs/msg/Pose.idl
                    ${_ros_idl}/geometry_msgs/msg/Twist.idl ${_ros_idl}/sensor_msgs/msg/PointField.idl
                    ${_ros_idl}/sensor_msgs/msg/PointCloud2.idl)
idlc_generate(TARGET bench_typed_c NO_TYPE_INFO FEATURES case-sensitive DEFAULT_EXTENSIBILITY final
              BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/idl INCLUDES ${_ros_idl}
              FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/bench_msgs/msg/Odometry.idl)
add_executable(bench_typed_cyclone typed_cyclone_peer.c)
target_link_libraries(bench_typed_cyclone PRIVATE bench_typed_c bench_typed_ros_c CycloneDDS::ddsc)
if(COMPAGE_BUILD_TESTS)
  # Keeps bench_typed working: every cell must measure something (a few seconds).
  add_test(NAME bench_typed_quick COMMAND bench_typed --quick)
  set_tests_properties(bench_typed_quick PROPERTIES TIMEOUT 120 LABELS bench)
endif()
