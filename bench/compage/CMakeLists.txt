# bench_compage: start-up, shutdown and restart of compage systems (threads, process groups,
# a killed group), with its own small plugin, kept out of the main plugin folder so that
# `compage list` stays clean.
compage_add_component(bench_compage_probe SOURCES probe_plugin.cpp NO_INSTALL
  OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/plugins")
target_include_directories(bench_compage_probe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(bench_compage bench_compage.cpp)
target_include_directories(bench_compage PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bench_compage PRIVATE compage::compage fmt::fmt ${CMAKE_DL_LIBS})
target_compile_definitions(bench_compage PRIVATE
  BENCH_COMPAGE_EXECUTABLE="$<TARGET_FILE:compage_cli>"
  BENCH_COMPAGE_PLUGIN="$<TARGET_FILE:bench_compage_probe>")
add_dependencies(bench_compage compage_cli bench_compage_probe)
compage_target_warnings(bench_compage)
