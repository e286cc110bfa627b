# icom's idlc generator plugin: idlc (cyclonedds-tools) parses IDL with Cyclone's front end and
# hands the tree to this module, which writes the C++ headers of icom_add_messages
# (cmake/IcomMessages.cmake). C, because Cyclone's idl headers do not compile as C++.
add_library(icom_idlc_plugin MODULE plugin.c emit.c names.c)
add_library(compage::icom_idlc_plugin ALIAS icom_idlc_plugin)
set_target_properties(icom_idlc_plugin PROPERTIES
  OUTPUT_NAME cycloneddsidlicom          # idlc's own naming: -l icom finds libcycloneddsidlicom.so
  PREFIX lib
  C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
  C_VISIBILITY_PRESET hidden             # only generate() is exported
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/icom"
  EXPORT_NAME icom_idlc_plugin)
# A build tool that idlc (not sanitised) loads: none of the folder-wide options. With
# COMPAGE_SANITIZE's flags idlc cannot load it ("ASan runtime does not come first") and every
# icom_add_messages rule fails (the asan and tsan presets did).
set_target_properties(icom_idlc_plugin PROPERTIES COMPILE_OPTIONS "" LINK_OPTIONS "")
target_compile_options(icom_idlc_plugin PRIVATE -Wall -Wextra -Wconversion -Wshadow
  -Werror=implicit-function-declaration $<$<BOOL:${COMPAGE_WERROR}>:-Werror>)
target_link_libraries(icom_idlc_plugin PRIVATE CycloneDDS::idl m)
install(TARGETS icom_idlc_plugin EXPORT compageTargets
  LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}/icom")
