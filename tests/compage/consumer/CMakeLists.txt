# Out-of-tree consumer: builds project/ against this build installed into a temporary prefix.
# Needs the whole build (it installs it); labelled `consumer`, not `core`.
find_program(COMPAGE_BASH bash REQUIRED)
set(_compage_consumer_flags "")
if(COMPAGE_SANITIZE)
  string(REPLACE ";" "," _compage_consumer_san "${COMPAGE_SANITIZE}")
  set(_compage_consumer_flags "-fsanitize=${_compage_consumer_san} -fno-omit-frame-pointer")
endif()
add_test(NAME compage.consumer
  COMMAND "${COMPAGE_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/run_consumer_test.sh"
          "${CMAKE_BINARY_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/project" "${CMAKE_COMMAND}"
          "${CMAKE_GENERATOR}" "${CMAKE_CXX_COMPILER}" "${_compage_consumer_flags}")
set_tests_properties(compage.consumer PROPERTIES TIMEOUT 300 LABELS consumer)
