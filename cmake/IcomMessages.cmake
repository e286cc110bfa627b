# icom_add_messages(<target> FILES <idl>... [BASE_DIR <dir>] [INCLUDES <dir>...] [NO_INSTALL])
#
# Generates C++ message types from IDL files (docs/messages.md) and makes <target> an
# INTERFACE (header-only) library of them, linked to icom::icom: `target_link_libraries(x
# PRIVATE <target>)` and `#include <pkg/msg/Name.hpp>` for `<BASE_DIR>/pkg/msg/Name.idl`.
# Works in this source tree and, through find_package(compage), in any other CMake project.
#
# - FILES: the IDL files (relative to the current source folder, or absolute), all below
#   BASE_DIR (default: the current source folder); each gives one header, at its path relative
#   to BASE_DIR with .hpp for .idl.
# - INCLUDES: folders `#include "..."` in the IDL is searched in (BASE_DIR always is). The
#   shipped ROS 2 messages (ICOM_MESSAGES_IDL_DIR: icom/msg here, <prefix>/share/icom/msg
#   installed) are searched last, and <target> links icom::messages, their headers.
# - NO_INSTALL: without it, `cmake --install` puts the headers in
#   <prefix>/include/<target>/, the target's include folder once installed.
#
# idlc (cyclonedds-tools) runs with icom's generator plugin (libcycloneddsidlicom.so) as
# `idlc -f case-sensitive -x final -l <plugin> -I <dirs> -b <BASE_DIR> -o <out> <file>`
# through this file in script mode, which fails when idlc wrote no header (idlc exits 0 when it
# cannot load a plugin) and only touches headers whose text changed. Every header is
# regenerated when any IDL of the call, of its INCLUDES or of the shipped messages changes.
# ICOM_IDLC_PLUGIN (a path) overrides the plugin.

# ---- script mode: one generation run (the build rule) -----------------------------------------
if(CMAKE_SCRIPT_MODE_FILE AND ICOM_MESSAGES_RUN)
  string(REPLACE "|" ";" _files "${FILES}")
  string(REPLACE "|" ";" _includes "${INCLUDES}")
  set(_include_args "")
  foreach(dir IN LISTS _includes)
    list(APPEND _include_args -I "${dir}")
  endforeach()
  set(_tmp "${OUT}/.icom_generate.tmp")
  file(REMOVE_RECURSE "${_tmp}")
  file(MAKE_DIRECTORY "${_tmp}")
  foreach(idl IN LISTS _files)
    file(RELATIVE_PATH _rel "${BASE}" "${idl}")
    string(REGEX REPLACE "\\.idl$" ".hpp" _rel "${_rel}")
    execute_process(
      COMMAND "${IDLC}" -f case-sensitive -x final -l "${PLUGIN}" ${_include_args} -b "${BASE}" -o "${_tmp}" "${idl}"
      RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _err)
    if(NOT _rc EQUAL 0)
      file(REMOVE_RECURSE "${_tmp}")
      message(FATAL_ERROR "icom_add_messages: idlc failed (${_rc}) on ${idl}:\n${_out}${_err}")
    endif()
    if(NOT EXISTS "${_tmp}/${_rel}")
      file(REMOVE_RECURSE "${_tmp}")
      message(FATAL_ERROR "icom_add_messages: idlc wrote no ${_rel} for ${idl} (could it load the "
                          "generator plugin ${PLUGIN}?):\n${_out}${_err}")
    endif()
    string(STRIP "${_out}${_err}" _said)
    if(NOT _said STREQUAL "")
      message("${_said}")  # warnings (@key ignored, ...)
    endif()
    get_filename_component(_dir "${OUT}/${_rel}" DIRECTORY)
    file(MAKE_DIRECTORY "${_dir}")
    file(COPY_FILE "${_tmp}/${_rel}" "${OUT}/${_rel}" ONLY_IF_DIFFERENT)
  endforeach()
  file(REMOVE_RECURSE "${_tmp}")
  return()
endif()

# ---- configure mode ---------------------------------------------------------------------------
function(icom_add_messages target)
  set(script "${CMAKE_CURRENT_FUNCTION_LIST_FILE}")  # this file, the build rule's wrapper
  cmake_parse_arguments(ARG "NO_INSTALL" "BASE_DIR" "FILES;INCLUDES" ${ARGN})
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "icom_add_messages(${target}): unknown arguments ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT ARG_FILES)
    message(FATAL_ERROR "icom_add_messages(${target}): FILES is required")
  endif()
  if(NOT ARG_BASE_DIR)
    set(ARG_BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  endif()
  get_filename_component(base "${ARG_BASE_DIR}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

  find_program(ICOM_IDLC_EXECUTABLE idlc DOC "Cyclone DDS IDL compiler (Debian: cyclonedds-tools)")
  if(NOT ICOM_IDLC_EXECUTABLE)
    message(FATAL_ERROR "icom_add_messages(${target}): idlc not found (Debian: apt install cyclonedds-tools)")
  endif()
  if(ICOM_IDLC_PLUGIN)
    set(plugin "${ICOM_IDLC_PLUGIN}")
    set(plugin_depends "")
  elseif(TARGET compage::icom_idlc_plugin)
    set(plugin "$<TARGET_FILE:compage::icom_idlc_plugin>")
    set(plugin_depends "${plugin}")
  else()
    message(FATAL_ERROR "icom_add_messages(${target}): no generator plugin (compage::icom_idlc_plugin; "
                        "find_package(compage) defines it, or set ICOM_IDLC_PLUGIN)")
  endif()

  set(includes "${base}")
  foreach(dir IN LISTS ARG_INCLUDES)
    get_filename_component(dir "${dir}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    list(APPEND includes "${dir}")
  endforeach()
  if(ICOM_MESSAGES_IDL_DIR)
    list(APPEND includes "${ICOM_MESSAGES_IDL_DIR}")
  endif()
  list(REMOVE_DUPLICATES includes)

  set(out "${CMAKE_CURRENT_BINARY_DIR}/${target}_idl")
  set(files "")
  set(headers "")
  foreach(idl IN LISTS ARG_FILES)
    get_filename_component(idl "${idl}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    file(RELATIVE_PATH rel "${base}" "${idl}")
    if(rel MATCHES "^\\.\\./" OR IS_ABSOLUTE "${rel}" OR NOT idl MATCHES "\\.idl$")
      message(FATAL_ERROR "icom_add_messages(${target}): ${idl} is not an .idl file below BASE_DIR ${base}")
    endif()
    string(REGEX REPLACE "\\.idl$" ".hpp" rel "${rel}")
    list(APPEND files "${idl}")
    list(APPEND headers "${out}/${rel}")
  endforeach()
  # Every IDL an #include could reach: a change to any regenerates (unchanged headers keep
  # their time stamps, so only what really changed recompiles).
  set(depends "${files}")
  foreach(dir IN LISTS includes)
    file(GLOB_RECURSE found CONFIGURE_DEPENDS "${dir}/*.idl")
    list(APPEND depends ${found})
  endforeach()
  list(REMOVE_DUPLICATES depends)

  string(REPLACE ";" "|" files_arg "${files}")
  string(REPLACE ";" "|" includes_arg "${includes}")
  list(LENGTH headers count)
  add_custom_command(OUTPUT ${headers}
    COMMAND "${CMAKE_COMMAND}" -DICOM_MESSAGES_RUN=1 "-DIDLC=${ICOM_IDLC_EXECUTABLE}" "-DPLUGIN=${plugin}"
            "-DBASE=${base}" "-DOUT=${out}" "-DFILES=${files_arg}" "-DINCLUDES=${includes_arg}"
            -P "${script}"
    DEPENDS ${depends} ${plugin_depends} "${script}"
    COMMENT "icom_add_messages(${target}): generating ${count} C++ header(s) with idlc"
    VERBATIM)
  add_library(${target} INTERFACE ${headers})
  target_include_directories(${target} INTERFACE "$<BUILD_INTERFACE:${out}>")
  if(TARGET icom::icom)
    target_link_libraries(${target} INTERFACE icom::icom)
  else()
    target_link_libraries(${target} INTERFACE compage::icom)
  endif()
  if(TARGET icom::messages AND NOT target STREQUAL "icom_messages")
    target_link_libraries(${target} INTERFACE icom::messages)
  endif()
  if(TARGET icom_idlc_plugin AND NOT ICOM_IDLC_PLUGIN)  # this source tree: build the plugin first
    add_dependencies(${target} icom_idlc_plugin)
  endif()
  if(NOT ARG_NO_INSTALL)
    include(GNUInstallDirs)
    install(DIRECTORY "${out}/" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/${target}"
            FILES_MATCHING PATTERN "*.hpp" PATTERN ".icom_generate.tmp" EXCLUDE)
    target_include_directories(${target} INTERFACE "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/${target}>")
  endif()
endfunction()
