cmake_minimum_required(VERSION 3.25)
project(compage VERSION 0.1.0 DESCRIPTION "Component manager and zero-copy communication" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(CompageOptions)      # options, warnings, sanitizers
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Everything lands in one tree: build/bin/compage, build/lib/libcompage.so and the plugins in
# build/lib/compage/, the same relative layout as an installed prefix, so the CLI finds the
# plugins of the tree it was built in without any environment.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(COMPAGE_PLUGIN_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/compage")
set(COMPAGE_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/compage")
# Installed binaries find libcompage.so relative to themselves.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};$ORIGIN/..")

find_package(Threads REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)   # command line of the compage tool
find_package(nlohmann_json 3 REQUIRED)  # control endpoint documents, `compage status --json`
find_package(PkgConfig REQUIRED)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)

include(CompageComponent)    # compage_add_component()
include(IcomMessages)        # icom_add_messages(): C++ message types from IDL
set(ICOM_MESSAGES_IDL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/icom/msg")  # the shipped ROS 2 IDL

add_subdirectory(icom)       # usable on its own; compage builds on it
add_subdirectory(compage)
add_subdirectory(components)
if(COMPAGE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COMPAGE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# ---- install / package ----------------------------------------------------------------------
install(EXPORT compageTargets NAMESPACE compage:: DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/compage")
configure_package_config_file(cmake/compageConfig.cmake.in
  "${CMAKE_BINARY_DIR}/compageConfig.cmake"
  INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/compage"
  PATH_VARS COMPAGE_PLUGIN_INSTALL_DIR)
write_basic_package_version_file("${CMAKE_BINARY_DIR}/compageConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES
  "${CMAKE_BINARY_DIR}/compageConfig.cmake"
  "${CMAKE_BINARY_DIR}/compageConfigVersion.cmake"
  cmake/CompageComponent.cmake
  cmake/IcomMessages.cmake
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/compage")
