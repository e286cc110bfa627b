# icom's IDL generator (icom/idlc, cmake/IcomMessages.cmake) and the shipped messages (icom/msg).
# tests/idl/sample.idl and idl/gen_test/msg/*.idl through icom_add_messages, as a user's
# project does; the shipped types come in through icom::messages, which icom_add_messages links.
icom_add_messages(idl_generator_sample BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/.. FILES ../sample.idl NO_INSTALL)
icom_add_messages(idl_generator_features BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/idl NO_INSTALL
  FILES idl/gen_test/msg/Features.idl idl/gen_test/msg/User.idl)

# The compile-time checks: built on every build; a wrong shape fails the build.
add_library(idl_generator_shape OBJECT generated_shape.cpp)
target_link_libraries(idl_generator_shape PRIVATE idl_generator_sample idl_generator_features)
compage_target_warnings(idl_generator_shape)

# The generated code equals tests/idl/handwritten_sample.hpp (after the include lines).
add_test(NAME idl.generator.sample_shape
  COMMAND ${CMAKE_COMMAND} -DMODE=shape
          -DFILE=${CMAKE_CURRENT_BINARY_DIR}/idl_generator_sample_idl/sample.hpp
          -DEXPECTED=${CMAKE_CURRENT_SOURCE_DIR}/../handwritten_sample.hpp
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/sample_shape
          -P ${CMAKE_CURRENT_SOURCE_DIR}/generator_check.cmake)
set_tests_properties(idl.generator.sample_shape PROPERTIES TIMEOUT 30 LABELS idl)

# What icom cannot carry is refused at its file:line, with a non-zero exit.
find_program(ICOM_IDLC_EXECUTABLE idlc REQUIRED)
file(GLOB refused_idl CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/refused/*.idl)
foreach(idl IN LISTS refused_idl)
  get_filename_component(name ${idl} NAME_WE)
  add_test(NAME idl.generator.refused.${name}
    COMMAND ${CMAKE_COMMAND} -DMODE=refused -DFILE=${idl} -DIDLC=${ICOM_IDLC_EXECUTABLE}
            -DPLUGIN=$<TARGET_FILE:icom_idlc_plugin> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/refused_${name}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/generator_check.cmake)
  set_tests_properties(idl.generator.refused.${name} PROPERTIES TIMEOUT 30 LABELS idl)
endforeach()

# idlc exits 0 when it cannot load the plugin: the build rule's wrapper fails instead.
add_test(NAME idl.generator.missing_plugin_fails_the_rule
  COMMAND ${CMAKE_COMMAND} -DMODE=noplugin -DFILE=${CMAKE_CURRENT_SOURCE_DIR}/../sample.idl
          -DIDLC=${ICOM_IDLC_EXECUTABLE} -DPLUGIN=$<TARGET_FILE:icom_idlc_plugin>
          -DSCRIPT=${PROJECT_SOURCE_DIR}/cmake/IcomMessages.cmake -DWORK=${CMAKE_CURRENT_BINARY_DIR}/missing_plugin
          -P ${CMAKE_CURRENT_SOURCE_DIR}/generator_check.cmake)
set_tests_properties(idl.generator.missing_plugin_fails_the_rule PROPERTIES TIMEOUT 60 LABELS idl)

# Run-time checks: registration by both names, descriptions, and the 96-byte vector through the
# static codec (compiled in once icom/idl/cdr_codec.hpp exists).
add_executable(icom_idl_generator_tests generated_types_test.cpp generated_shape.cpp)
target_link_libraries(icom_idl_generator_tests PRIVATE idl_generator_sample idl_generator_features
  GTest::gtest_main)
compage_target_warnings(icom_idl_generator_tests)
gtest_discover_tests(icom_idl_generator_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 30 LABELS idl)
