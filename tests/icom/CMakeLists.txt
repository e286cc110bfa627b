# icom tests: unit tests (one process, threads) and integration tests (real processes
# started from icom_test_peer). Every name they create includes the test process' pid.

add_executable(icom_unit_tests options_test.cpp patterns_test.cpp statistics_test.cpp typed_messages_test.cpp)
target_link_libraries(icom_unit_tests PRIVATE icom::icom GTest::gtest_main)
# statistics_test.cpp tests the transports' latency histogram (icom/src/endpoint_counters.hpp).
target_include_directories(icom_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/icom/src)
compage_target_warnings(icom_unit_tests)
# Labels for every test of this directory (gtest_discover_tests flattens a LABELS list).
set_property(DIRECTORY PROPERTY LABELS core icom)

# PRE_TEST: discovered when ctest runs, so building never runs (sanitized) test binaries.
gtest_discover_tests(icom_unit_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 60)

# The other process of the multi-process tests: publishes, subscribes, pushes, pulls,
# requests or replies as told on its command line.
add_executable(icom_test_peer test_peer.cpp)
target_link_libraries(icom_test_peer PRIVATE icom::icom)
compage_target_warnings(icom_test_peer)

add_executable(icom_integration_tests multiprocess_test.cpp corruption_test.cpp squat_test.cpp)
target_link_libraries(icom_integration_tests PRIVATE icom::icom GTest::gtest_main)
target_compile_definitions(icom_integration_tests PRIVATE ICOM_TEST_PEER="$<TARGET_FILE:icom_test_peer>")
# The corruption tests scribble over segments: they need to know the private layout.
target_include_directories(icom_integration_tests PRIVATE ${PROJECT_SOURCE_DIR}/icom/src)
add_dependencies(icom_integration_tests icom_test_peer)
compage_target_warnings(icom_integration_tests)
gtest_discover_tests(icom_integration_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 60)

# The lock-free fast paths (racing keep_latest writers, the lane head, the publish clock);
# white-box like the corruption tests.
add_executable(icom_fastpath_tests fastpath_test.cpp)
target_link_libraries(icom_fastpath_tests PRIVATE icom::icom GTest::gtest_main)
target_include_directories(icom_fastpath_tests PRIVATE ${PROJECT_SOURCE_DIR}/icom/src)
compage_target_warnings(icom_fastpath_tests)
gtest_discover_tests(icom_fastpath_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 60)
