# Test suite. Every test is registered with ctest, has a TIMEOUT, and can run in parallel
# with the others (no fixed names, ports or files). Labels: `core` and `dds` tests also run
# under AddressSanitizer+UBSan and ThreadSanitizer (scripts/test), except those labelled `ros2`
# (a Python client from PyPI) and `fuzz` (clang's libFuzzer).
find_package(GTest REQUIRED)
include(GoogleTest)
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/support)  # helpers shared by the test programs

add_subdirectory(compage)
add_subdirectory(icom)
add_subdirectory(idl)   # typed IDL messages: descriptions, registry, CDR codecs
add_subdirectory(idl/generator)  # icom_add_messages, the idlc plugin, the shipped messages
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

# The documentation's examples, run and compiled as a reader would (markers in the pages:
# tests/docs/check_doc_examples.py), in a scratch folder with the shipped configs renamed per run.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
set(COMPAGE_DOC_PAGES README.md docs/getting-started.md docs/components.md docs/configuration.md
    docs/icom.md docs/messages.md docs/placement.md docs/stereo.md docs/benchmarks.md)
add_test(NAME docs_examples
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_doc_examples.py
          --source ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR} --cxx ${CMAKE_CXX_COMPILER}
          "--include=$<JOIN:$<TARGET_PROPERTY:compage,INTERFACE_INCLUDE_DIRECTORIES>;$<TARGET_PROPERTY:icom,INTERFACE_INCLUDE_DIRECTORIES>,;--include=>"
          "--define=$<JOIN:$<TARGET_PROPERTY:spdlog::spdlog,INTERFACE_COMPILE_DEFINITIONS>,;--define=>"
          ${COMPAGE_DOC_PAGES}
  COMMAND_EXPAND_LISTS)
set_tests_properties(docs_examples PROPERTIES TIMEOUT 600 LABELS docs)

# The plots of docs/benchmarks.md, drawn again from the committed outputs (bench/results/) into
# the build tree: the plot script keeps reading what the benchmarks print. Debian's python3 has
# python3-matplotlib (scripts/setup); a Python found earlier on PATH may not.
add_test(NAME bench_plots
  COMMAND sh -c "for py in \"$0\" /usr/bin/python3; do \"$py\" -c 'import matplotlib' 2>/dev/null && exec \"$py\" \"$1\" --require-all --out \"$2\"; done; echo 'bench_plots: no python3 with matplotlib (scripts/setup installs python3-matplotlib)'; exit 1"
          ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/plot_benchmarks.py ${CMAKE_CURRENT_BINARY_DIR}/bench_plots)
set_tests_properties(bench_plots PROPERTIES TIMEOUT 120 LABELS docs)
