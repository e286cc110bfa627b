# libcompage: component API, plugin registry, .ini configuration, runtime (src/runtime/:
# running a whole system, public entry point compage/runner.hpp).
add_library(compage SHARED
  src/config/builtin_keys.cpp
  src/config/hosts.cpp
  src/config/instance.cpp
  src/config/process_groups.cpp
  src/config/reference.cpp
  src/config/system_config.cpp
  src/config/system_section.cpp
  src/config/topics.cpp
  src/config/validator.cpp
  src/context.cpp
  src/ini_document.cpp
  src/parameter.cpp
  src/elf_symbols.cpp
  src/registry.cpp
  src/statistics.cpp
  src/system.cpp
  src/text.cpp
  src/thread_settings.cpp
  src/runtime/child_command.cpp
  src/runtime/child_note.cpp
  src/runtime/control_protocol.cpp
  src/runtime/control_server.cpp
  src/runtime/in_process.cpp
  src/runtime/janitor.cpp
  src/runtime/run_lock.cpp
  src/runtime/runner.cpp
  src/runtime/signal_waiter.cpp
  src/runtime/status_query.cpp
  src/runtime/supervisor.cpp
)
add_library(compage::compage ALIAS compage)
target_include_directories(compage PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(compage PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")  # private headers by room: "config/...", "runtime/..."
target_link_libraries(compage PUBLIC icom::icom spdlog::spdlog Threads::Threads PRIVATE PkgConfig::INIH nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
target_compile_features(compage PUBLIC cxx_std_20)
target_compile_definitions(compage PRIVATE
  COMPAGE_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/compage"
  COMPAGE_RELATIVE_PLUGIN_DIR="${CMAKE_INSTALL_LIBDIR}/compage")
set_target_properties(compage PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME compage)
compage_target_warnings(compage)

# The command-line tool.
add_executable(compage_cli app/main.cpp app/graph.cpp)
set_target_properties(compage_cli PROPERTIES OUTPUT_NAME compage EXPORT_NAME cli)
target_link_libraries(compage_cli PRIVATE compage::compage CLI11::CLI11 nlohmann_json::nlohmann_json)
target_include_directories(compage_cli PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")  # runtime/*.hpp

compage_target_warnings(compage_cli)
add_executable(compage::cli ALIAS compage_cli)

install(TARGETS compage compage_cli EXPORT compageTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/compage DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# An example of embedding compage (docs/getting-started.md, "Embedding compage"): a program of
# its own that runs a system through compage/runner.hpp. Built, tested (embed_test.cpp), not installed.
add_executable(compage_embed_example examples/embed.cpp)
set_target_properties(compage_embed_example PROPERTIES OUTPUT_NAME compage-embed)
target_link_libraries(compage_embed_example PRIVATE compage::compage)
compage_target_warnings(compage_embed_example)
