# compage tests: unit tests and integration tests as separate programs, test plugins built
# into test-only directories, and an out-of-tree consumer of the installed package.
#
# Every test has a ctest TIMEOUT, works in a temporary directory of its own and can run in
# parallel with the others. `core` tests also run under ASan+UBSan and TSan.

# Every test below (the consumer's too) is labelled `compage`; the gtest programs add `core`.
# (A LABELS list given to gtest_discover_tests would be flattened into separate arguments.)
set_property(DIRECTORY PROPERTY LABELS compage)

add_subdirectory(plugins)   # sets COMPAGE_TEST_PLUGIN_DEFINITIONS

function(compage_test_program name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/support")
  target_link_libraries(${name} PRIVATE compage::compage GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${COMPAGE_TEST_PLUGIN_DEFINITIONS})
  add_dependencies(${name} compage_test_plugins)
  compage_target_warnings(${name})
endfunction()

compage_test_program(compage_unit_tests
  unit/child_command_test.cpp
  unit/config_test.cpp
  unit/parameter_test.cpp
  unit/placement_config_test.cpp
  unit/restart_rule_test.cpp
  unit/statistics_test.cpp)
target_include_directories(compage_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/compage/src")  # runtime/*.hpp
gtest_discover_tests(compage_unit_tests
  TEST_PREFIX "compage.unit."
  DISCOVERY_MODE PRE_TEST
  PROPERTIES TIMEOUT 60 LABELS core)

compage_test_program(compage_integration_tests
  integration/cli_test.cpp
  integration/embed_test.cpp
  integration/graph_test.cpp
  integration/loader_test.cpp
  integration/hosts_test.cpp
  integration/placement_test.cpp
  integration/runner_test.cpp
  integration/status_test.cpp
  integration/system_test.cpp
  integration/wiring_test.cpp)
target_compile_definitions(compage_integration_tests PRIVATE COMPAGE_TEST_CLI="$<TARGET_FILE:compage_cli>"
  COMPAGE_TEST_EMBED="$<TARGET_FILE:compage_embed_example>")
# status_test speaks the control protocol itself (compage/src/runtime/control_protocol.hpp, in libcompage
# but not installed).
target_include_directories(compage_integration_tests PRIVATE "${PROJECT_SOURCE_DIR}/compage/src")
target_link_libraries(compage_integration_tests PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(compage_integration_tests compage_cli compage_embed_example demo)  # the demo systems run too
# DdsTopic.* runs Cyclone DDS in the test process: under TSan its uninstrumented internals are
# suppressed with the DDS tests' file (which says why; reports involving our code still fail).
set(COMPAGE_INTEGRATION_ENV "")
if(COMPAGE_SANITIZE MATCHES "thread")
  set(COMPAGE_INTEGRATION_ENV ENVIRONMENT
      "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=${PROJECT_SOURCE_DIR}/tests/dds/tsan.supp")
endif()
# 180 s: the two-host test runs Cyclone DDS in four processes, slow under the sanitizers;
# every wait inside the tests has its own, shorter limit.
gtest_discover_tests(compage_integration_tests
  TEST_PREFIX "compage.integration."
  DISCOVERY_MODE PRE_TEST
  PROPERTIES TIMEOUT 180 LABELS core ${COMPAGE_INTEGRATION_ENV})

add_subdirectory(consumer)
