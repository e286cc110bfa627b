# Test plugins. Each class of plugin lands in a directory of its own under this build folder,
# never in the main plugin folder, so `compage list` stays clean for users and a scan of
# good/ loads without failure.
set(COMPAGE_TEST_PLUGIN_ROOT "${CMAKE_CURRENT_BINARY_DIR}")

compage_add_component(compage_test_components SOURCES good/test_components.cpp
  NO_INSTALL OUTPUT_DIRECTORY "${COMPAGE_TEST_PLUGIN_ROOT}/good")
compage_add_component(compage_test_more SOURCES good/test_more.cpp
  NO_INSTALL OUTPUT_DIRECTORY "${COMPAGE_TEST_PLUGIN_ROOT}/good")

compage_add_component(compage_test_abi_mismatch SOURCES abi/test_abi_mismatch.cpp
  NO_INSTALL OUTPUT_DIRECTORY "${COMPAGE_TEST_PLUGIN_ROOT}/abi")
target_compile_definitions(compage_test_abi_mismatch PRIVATE COMPAGE_ABI_VERSION=999)

# Left with an undefined symbol on purpose: shared objects may link with undefined
# symbols (no -Wl,--no-undefined / -z defs), and dlopen(RTLD_NOW) has to refuse it.
compage_add_component(compage_test_undefined_symbol SOURCES undefined/test_undefined_symbol.cpp
  NO_INSTALL OUTPUT_DIRECTORY "${COMPAGE_TEST_PLUGIN_ROOT}/undefined")
target_link_options(compage_test_undefined_symbol PRIVATE -Wl,-z,undefs)

compage_add_component(compage_test_duplicate SOURCES duplicate/test_duplicate.cpp
  NO_INSTALL OUTPUT_DIRECTORY "${COMPAGE_TEST_PLUGIN_ROOT}/duplicate")

compage_add_component(compage_test_empty SOURCES empty/test_empty.cpp
  NO_INSTALL OUTPUT_DIRECTORY "${COMPAGE_TEST_PLUGIN_ROOT}/empty")

compage_add_component(compage_test_ports SOURCES ports/test_ports.cpp
  NO_INSTALL OUTPUT_DIRECTORY "${COMPAGE_TEST_PLUGIN_ROOT}/ports")

# Starts a thread while it is loaded (like OpenBLAS's pool): stop signals must still reach compage.
compage_add_component(compage_test_thread_at_load SOURCES thread_at_load/test_thread_at_load.cpp
  NO_INSTALL OUTPUT_DIRECTORY "${COMPAGE_TEST_PLUGIN_ROOT}/thread_at_load")

add_custom_target(compage_test_plugins DEPENDS compage_test_thread_at_load compage_test_components compage_test_more compage_test_ports
  compage_test_abi_mismatch compage_test_undefined_symbol compage_test_duplicate compage_test_empty)

# Paths handed to the test programs as compile definitions.
set(COMPAGE_TEST_PLUGIN_DEFINITIONS
  COMPAGE_TEST_GOOD_DIR="$<TARGET_FILE_DIR:compage_test_components>"
  COMPAGE_TEST_THREAD_AT_LOAD_DIR="$<TARGET_FILE_DIR:compage_test_thread_at_load>"
  COMPAGE_TEST_GOOD_PLUGIN="$<TARGET_FILE:compage_test_components>"
  COMPAGE_TEST_MORE_PLUGIN="$<TARGET_FILE:compage_test_more>"
  COMPAGE_TEST_ABI_DIR="$<TARGET_FILE_DIR:compage_test_abi_mismatch>"
  COMPAGE_TEST_ABI_PLUGIN="$<TARGET_FILE:compage_test_abi_mismatch>"
  COMPAGE_TEST_UNDEFINED_PLUGIN="$<TARGET_FILE:compage_test_undefined_symbol>"
  COMPAGE_TEST_DUPLICATE_PLUGIN="$<TARGET_FILE:compage_test_duplicate>"
  COMPAGE_TEST_EMPTY_PLUGIN="$<TARGET_FILE:compage_test_empty>"
  COMPAGE_TEST_PORTS_PLUGIN="$<TARGET_FILE:compage_test_ports>"
  COMPAGE_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PARENT_SCOPE)
