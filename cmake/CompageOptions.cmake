# Build options of the compage project, all prefixed COMPAGE_.
option(COMPAGE_WERROR "Treat compiler warnings as errors" OFF)
option(COMPAGE_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(COMPAGE_BUILD_STEREO "Build the stereo pipeline (needs OpenCV, Eigen)" ON)
option(COMPAGE_BUILD_BENCHMARKS "Build the benchmark programs in bench/" ${PROJECT_IS_TOP_LEVEL})
set(COMPAGE_SANITIZE "" CACHE STRING "Sanitizers: '', 'address;undefined' or 'thread'")

# Warnings apply to our own targets only (compage_target_warnings), never to consumers.
set(COMPAGE_WARNING_FLAGS -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wno-sign-conversion)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 at -O3 (the release preset) reports -Wrestrict inside std::string's own operator+ and
  # insert (GCC bug 105329, fixed in GCC 13): a false positive in the standard library, not ours.
  list(APPEND COMPAGE_WARNING_FLAGS -Wno-restrict)
endif()
if(COMPAGE_WERROR)
  list(APPEND COMPAGE_WARNING_FLAGS -Werror)
endif()

function(compage_target_warnings target)
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${COMPAGE_WARNING_FLAGS}>)
endfunction()

if(COMPAGE_SANITIZE)
  string(REPLACE ";" "," _compage_san "${COMPAGE_SANITIZE}")
  add_compile_options(-fsanitize=${_compage_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_compage_san})
  message(STATUS "compage: sanitizers ${_compage_san}")
endif()
