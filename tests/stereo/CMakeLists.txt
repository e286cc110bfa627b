# stereo_core tests: every stage against an independent reference (OpenCV or a plain scalar
# implementation written in the test), every SIMD path against the scalar path, bad input.
set_property(DIRECTORY PROPERTY LABELS stereo)

add_executable(stereo_unit_tests
  support/test_images.cpp
  deinterleave_test.cpp
  demosaic_test.cpp
  remap_test.cpp
  calibration_test.cpp
  features_test.cpp
  census_matcher_test.cpp
  backends_test.cpp
  evaluation_test.cpp
  isa_coverage_test.cpp)
target_include_directories(stereo_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(stereo_unit_tests PRIVATE stereo::core GTest::gtest_main)
target_compile_definitions(stereo_unit_tests PRIVATE
  STEREO_TEST_DATA="/usr/share/doc/opencv-doc/examples/data")
compage_target_warnings(stereo_unit_tests)
gtest_discover_tests(stereo_unit_tests
  TEST_PREFIX "stereo."
  DISCOVERY_MODE PRE_TEST
  PROPERTIES TIMEOUT 120 LABELS stereo)
