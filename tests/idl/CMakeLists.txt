# Typed IDL messages (issue 16): run-time descriptions (describe<T>), the registry, the dynamic
# CDR codec, against the bytes Cyclone DDS wrote for tests/idl/sample.idl; the fuzz target's
# entry point runs over its corpus here too, so the ASan/TSan runs (label core) cover it.
set_property(DIRECTORY PROPERTY LABELS idl core)

add_executable(icom_idl_tests type_info_test.cpp dynamic_test.cpp agreement_test.cpp fuzz_corpus_test.cpp fuzz/fuzz_idl.cpp)
target_link_libraries(icom_idl_tests PRIVATE icom::icom icom::messages GTest::gtest_main)
target_include_directories(icom_idl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # for fuzz/
target_compile_definitions(icom_idl_tests PRIVATE IDL_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
compage_target_warnings(icom_idl_tests)
gtest_discover_tests(icom_idl_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 60)

# libFuzzer target for both CDR readers over every registered type (clang; not in sanitizer
# builds, which have their own flags). The codec has no Cyclone dependency: the target is the
# entry point and icom's idl sources. A short smoke run is a test; for a real campaign:
# build/tests/idl/fuzz/idl_fuzz_cdr -max_total_time=600 CORPUS_COPY
find_program(IDL_FUZZ_CLANG NAMES clang++-14 clang++)
if(IDL_FUZZ_CLANG AND NOT COMPAGE_SANITIZE)
  set(_fuzz ${CMAKE_CURRENT_BINARY_DIR}/fuzz/idl_fuzz_cdr)
  set(_sources ${PROJECT_SOURCE_DIR}/icom/src/idl/dynamic.cpp ${PROJECT_SOURCE_DIR}/icom/src/idl/registry.cpp
               ${PROJECT_SOURCE_DIR}/icom/src/idl/type_info.cpp)
  file(GLOB _headers ${PROJECT_SOURCE_DIR}/icom/include/icom/idl/*.hpp ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp
                     ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*.hpp)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
  add_custom_command(OUTPUT ${_fuzz}
    COMMAND ${IDL_FUZZ_CLANG} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
            -I${PROJECT_SOURCE_DIR}/icom/include -I${CMAKE_CURRENT_SOURCE_DIR}
            -I${PROJECT_BINARY_DIR}/icom/msg/icom_messages_idl  # icom::messages' generated headers
            -include ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/clang_value_workaround.hpp
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_idl.cpp ${_sources} -o ${_fuzz}
    DEPENDS fuzz/fuzz_idl.cpp ${_sources} ${_headers}
    COMMENT "libFuzzer target idl_fuzz_cdr (clang)")
  add_custom_target(idl_fuzz_cdr_target ALL DEPENDS ${_fuzz})
  add_dependencies(idl_fuzz_cdr_target icom_messages)
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/fuzz-corpus)
  add_test(NAME idl_fuzz_cdr_smoke
           COMMAND sh -c "rm -rf \"$1\" && mkdir -p \"$1\" && cp \"$2\"/* \"$1\"/ && exec \"$0\" -runs=100000 -max_len=4096 \"$1\""
                   ${_fuzz} ${_work} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus)
  set_tests_properties(idl_fuzz_cdr_smoke PROPERTIES TIMEOUT 120 LABELS "idl;fuzz")
endif()
