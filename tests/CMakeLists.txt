# Test suite. Every test is registered with ctest, has a TIMEOUT, and can run in parallel
# with the others (no fixed names, ports or files). Labels: `core` and `dds` tests also run
# under AddressSanitizer+UBSan and ThreadSanitizer (scripts/test), except those labelled `ros2`
# (a Python client from PyPI) and `fuzz` (clang's libFuzzer).
find_package(GTest REQUIRED)
include(GoogleTest)
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/support)  # helpers shared by the test programs

add_subdirectory(compage)
add_subdirectory(icom)
if(TARGET stereo_core)
  add_subdirectory(stereo)           # the pixel-processing library
  add_subdirectory(stereo_pipeline)  # the components, tools and configs, end to end
endif()

# Documentation generated from the code must match it.
add_test(NAME docs_reference
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:compage_cli>;reference"
          -DDOC=${PROJECT_SOURCE_DIR}/docs/configuration.md "-DNAME=compage reference"
          -P ${PROJECT_SOURCE_DIR}/cmake/CheckDocBlock.cmake)
set_tests_properties(docs_reference PROPERTIES TIMEOUT 30 LABELS docs)
add_subdirectory(dds)
