# compage_add_component(<name> SOURCES <files>... [LINK <targets>...] [NO_INSTALL])
#
# Builds a component plugin: a MODULE library named <name>.so that links compage::compage and
# lands next to the other plugins, where `compage` finds it. Works in this source tree and,
# through find_package(compage), in any other CMake project (find_package(compage) also
# defaults CMAKE_BUILD_TYPE to RelWithDebInfo where the project sets none).
#
# Where it installs: `cmake --install` puts <name>.so in <prefix>/lib/compage (the relative
# COMPAGE_PLUGIN_INSTALL_DIR) of the project's own install prefix. Installed into compage's
# prefix, the installed `compage` finds it by itself; installed elsewhere, add that folder
# with `compage ... -P <prefix>/lib/compage` or COMPAGE_PLUGIN_PATH. COMPAGE_PLUGIN_DIR holds
# the absolute path of compage's own plugin folder.
function(compage_add_component name)
  cmake_parse_arguments(ARG "NO_INSTALL" "OUTPUT_DIRECTORY" "SOURCES;LINK" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "compage_add_component(${name}): SOURCES is required")
  endif()
  add_library(${name} MODULE ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE compage::compage ${ARG_LINK})
  set_target_properties(${name} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET default)
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}")
  elseif(DEFINED COMPAGE_PLUGIN_OUTPUT_DIRECTORY)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${COMPAGE_PLUGIN_OUTPUT_DIRECTORY}")
  endif()
  if(COMMAND compage_target_warnings)
    compage_target_warnings(${name})
  endif()
  if(NOT ARG_NO_INSTALL)
    if(DEFINED COMPAGE_PLUGIN_INSTALL_DIR)
      install(TARGETS ${name} LIBRARY DESTINATION "${COMPAGE_PLUGIN_INSTALL_DIR}")
    else()
      include(GNUInstallDirs)
      install(TARGETS ${name} LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}/compage")
    endif()
  endif()
endfunction()
