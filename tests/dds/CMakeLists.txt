# DDS transport tests. Each test process uses its own Cyclone domain id (tests/support/dds_domain.hpp: claimed for the process's lifetime) and
# unique system names, so they run in parallel without crosstalk; Cyclone is pinned to
# loopback (icom's default configuration) except in the network-namespace test, whose
# addresses live only in the namespaces it creates.
set_property(DIRECTORY PROPERTY LABELS dds)

find_package(CycloneDDS REQUIRED)
# Under TSan, Cyclone's uninstrumented internals need suppressing (tsan.supp says why).
set(DDS_TEST_ENV "")
if(COMPAGE_SANITIZE MATCHES "thread")
  set(DDS_TEST_ENV ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp")
endif()
set(DDS_TEST_INCLUDES ${PROJECT_SOURCE_DIR}/icom/src)

# Unit tests: the decoder (and the fuzz target's entry over its corpus), options, and every
# pattern between Cyclone participants of one process.
# The wire type before icom_dds::Envelope2, for the test of a peer with the old layout.
idlc_generate(TARGET dds_test_old_envelope FILES icom_dds_v1.idl NO_TYPE_INFO)
add_executable(dds_unit_tests patterns_test.cpp publish_copy_test.cpp ros2_typed_test.cpp serdata_test.cpp decode_test.cpp
               typed_test.cpp shipped_types_test.cpp fuzz/fuzz_decode.cpp)
target_include_directories(dds_unit_tests PRIVATE ${DDS_TEST_INCLUDES})
# The generated wire types come from libicom (linking their sources again would define them twice).
target_include_directories(dds_unit_tests PRIVATE $<TARGET_PROPERTY:icom_dds_types,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(dds_unit_tests PRIVATE icom::icom icom::messages CycloneDDS::ddsc GTest::gtest_main dds_test_old_envelope)
target_compile_definitions(dds_unit_tests PRIVATE DDS_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
compage_target_warnings(dds_unit_tests)
gtest_discover_tests(dds_unit_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 120 ${DDS_TEST_ENV})

# The other process of the multi-process, namespace and interop tests.
add_executable(dds_test_peer dds_test_peer.cpp)
target_include_directories(dds_test_peer PRIVATE $<TARGET_PROPERTY:icom_dds_types,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(dds_test_peer PRIVATE icom::icom CycloneDDS::ddsc)
compage_target_warnings(dds_test_peer)

# ROS 2 interop with an independent client: PyPI cyclonedds in a venv of the build tree,
# created by a fixture (so only when the test runs). Skips (exit 77) if pip cannot install it.
set(DDS_PYTHON_VENV ${CMAKE_CURRENT_BINARY_DIR}/python-venv)
add_test(NAME dds_python_venv COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/setup_python_venv.sh ${DDS_PYTHON_VENV})
set_tests_properties(dds_python_venv PROPERTIES FIXTURES_SETUP dds_python TIMEOUT 300 LABELS "dds;ros2")
add_test(NAME dds_ros2_interop
         COMMAND sh -c "[ -x \"$0/bin/python3\" ] || { echo 'SKIP: no venv with PyPI cyclonedds'; exit 77; }; exec \"$0/bin/python3\" \"$1\" \"$2\" auto"
                 ${DDS_PYTHON_VENV} ${CMAKE_CURRENT_SOURCE_DIR}/ros2_interop_test.py $<TARGET_FILE:dds_test_peer>)
set_tests_properties(dds_ros2_interop PROPERTIES FIXTURES_REQUIRED dds_python TIMEOUT 120 SKIP_RETURN_CODE 77
                     LABELS "dds;ros2")
# Generated types on ros2 topics, both ways, with the same client (icom's side: ros2_typed_peer).
add_executable(ros2_typed_peer ros2_typed_peer.cpp)
target_link_libraries(ros2_typed_peer PRIVATE icom::icom icom::messages)
compage_target_warnings(ros2_typed_peer)
add_test(NAME dds_ros2_typed_interop
         COMMAND sh -c "[ -x \"$0/bin/python3\" ] || { echo 'SKIP: no venv with PyPI cyclonedds'; exit 77; }; exec \"$0/bin/python3\" \"$1\" \"$2\" auto"
                 ${DDS_PYTHON_VENV} ${CMAKE_CURRENT_SOURCE_DIR}/ros2_typed_interop_test.py $<TARGET_FILE:ros2_typed_peer>)
set_tests_properties(dds_ros2_typed_interop PROPERTIES FIXTURES_REQUIRED dds_python TIMEOUT 150 SKIP_RETURN_CODE 77
                     LABELS "dds;ros2")
# The stereo pipeline's results on a ros2 topic (compage + the stereo plugin), read by the same
# independent client: one valid sensor_msgs/Image per message, wall-clock stamps.
if(TARGET stereo AND TARGET compage_cli)
  add_test(NAME dds_ros2_stereo_results
           COMMAND sh -c "[ -x \"$0/bin/python3\" ] || { echo 'SKIP: no venv with PyPI cyclonedds'; exit 77; }; exec \"$0/bin/python3\" \"$1\" \"$2\" \"$3\""
                   ${DDS_PYTHON_VENV} ${CMAKE_CURRENT_SOURCE_DIR}/ros2_stereo_results_test.py $<TARGET_FILE:compage_cli>
                   $<TARGET_FILE_DIR:stereo>)
  set_tests_properties(dds_ros2_stereo_results PROPERTIES FIXTURES_REQUIRED dds_python TIMEOUT 120
                       SKIP_RETURN_CODE 77 LABELS "dds;ros2")
  # configs/stereo-ros2.ini (synthetic pair, a calibration of the test's): the rectified left
  # Image, its CameraInfo, the DisparityImage and the PointCloud2, each checked by the same client.
  add_test(NAME dds_ros2_stereo_outputs
           COMMAND sh -c "[ -x \"$0/bin/python3\" ] || { echo 'SKIP: no venv with PyPI cyclonedds'; exit 77; }; exec \"$0/bin/python3\" \"$1\" \"$2\" \"$3\" \"$4\""
                   ${DDS_PYTHON_VENV} ${CMAKE_CURRENT_SOURCE_DIR}/ros2_stereo_outputs_test.py $<TARGET_FILE:compage_cli>
                   $<TARGET_FILE_DIR:stereo> ${PROJECT_SOURCE_DIR}/configs/stereo-ros2.ini)
  set_tests_properties(dds_ros2_stereo_outputs PROPERTIES FIXTURES_REQUIRED dds_python TIMEOUT 120
                       SKIP_RETURN_CODE 77 LABELS "dds;ros2")
endif()

# Multi-process tests: real processes over loopback, and two network namespaces + veth.
add_executable(dds_integration_tests multiprocess_test.cpp)
target_link_libraries(dds_integration_tests PRIVATE icom::icom GTest::gtest_main)
target_compile_definitions(dds_integration_tests PRIVATE DDS_TEST_PEER="$<TARGET_FILE:dds_test_peer>")
add_dependencies(dds_integration_tests dds_test_peer)
compage_target_warnings(dds_integration_tests)
gtest_discover_tests(dds_integration_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 120 ${DDS_TEST_ENV})

# libFuzzer target for the sample decoder, with Debian's clang (only when it is installed; not
# in sanitizer builds, which have their own flags). The decoder has no Cyclone dependency, so
# the target is the decoder's source and the entry point. A short smoke run is a test; for a
# real campaign: build-dds/tests/dds/fuzz/dds_fuzz_decode -max_total_time=600 CORPUS_COPY
find_program(DDS_FUZZ_CLANG NAMES clang++-14 clang++)
if(DDS_FUZZ_CLANG AND NOT COMPAGE_SANITIZE)
  set(_fuzz ${CMAKE_CURRENT_BINARY_DIR}/fuzz/dds_fuzz_decode)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
  add_custom_command(OUTPUT ${_fuzz}
    COMMAND ${DDS_FUZZ_CLANG} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
            -I${PROJECT_SOURCE_DIR}/icom/src -I${PROJECT_SOURCE_DIR}/icom/include
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_decode.cpp ${PROJECT_SOURCE_DIR}/icom/src/dds/decode.cpp -o ${_fuzz}
    DEPENDS fuzz/fuzz_decode.cpp ${PROJECT_SOURCE_DIR}/icom/src/dds/decode.cpp ${PROJECT_SOURCE_DIR}/icom/src/dds/decode.hpp
            ${PROJECT_SOURCE_DIR}/icom/src/dds/cdr_reader.hpp
    COMMENT "libFuzzer target dds_fuzz_decode (clang)")
  add_custom_target(dds_fuzz_decode_target ALL DEPENDS ${_fuzz})
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/fuzz-corpus)
  add_test(NAME dds_fuzz_decode_smoke
           COMMAND sh -c "rm -rf \"$1\" && mkdir -p \"$1\" && cp \"$2\"/* \"$1\"/ && exec \"$0\" -runs=100000 -max_len=4096 \"$1\""
                   ${_fuzz} ${_work} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus)
  set_tests_properties(dds_fuzz_decode_smoke PROPERTIES TIMEOUT 120 LABELS "dds;fuzz")
endif()
