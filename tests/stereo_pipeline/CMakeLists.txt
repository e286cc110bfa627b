# Tests of the stereo pipeline's components and tools: the whole pipeline through icom in
# threads (compage::System) and in two compage processes over shm, replicas and order,
# calibration, bad input. Each test works in a temporary directory of its own.
set_property(DIRECTORY PROPERTY LABELS stereo)

add_executable(stereo_pipeline_tests
  pipeline_test.cpp
  bad_input_test.cpp
  process_test.cpp
  tools_test.cpp
  reorder_buffer_test.cpp
  ros_messages_test.cpp
  ${PROJECT_SOURCE_DIR}/components/stereo/plugin/ros_messages.cpp)
target_include_directories(stereo_pipeline_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/components/stereo/plugin)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
target_link_libraries(stereo_pipeline_tests PRIVATE compage::compage stereo::core stereo_pipeline_io icom::messages ${OpenCV_LIBS} GTest::gmock GTest::gtest_main)
target_compile_definitions(stereo_pipeline_tests PRIVATE
  STEREO_PLUGIN="$<TARGET_FILE:stereo>"
  COMPAGE_CLI="$<TARGET_FILE:compage_cli>"
  CALIBRATE_TOOL="$<TARGET_FILE:compage-calibrate>"
  EVAL_TOOL="$<TARGET_FILE:stereo-eval>"
  CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs"
  OPENCV_DATA="/usr/share/doc/opencv-doc/examples/data")
add_dependencies(stereo_pipeline_tests stereo compage_cli compage-calibrate stereo-eval)
compage_target_warnings(stereo_pipeline_tests)
gtest_discover_tests(stereo_pipeline_tests
  TEST_PREFIX "stereo_pipeline."
  DISCOVERY_MODE PRE_TEST
  PROPERTIES TIMEOUT 180)
