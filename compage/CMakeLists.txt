# libcompage: component API, plugin registry, .ini configuration, runtime.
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
)
add_library(compage::compage ALIAS compage)
target_include_directories(compage PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(compage PUBLIC icom::icom spdlog::spdlog Threads::Threads PRIVATE PkgConfig::INIH ${CMAKE_DL_LIBS})
target_compile_features(compage PUBLIC cxx_std_20)
target_compile_definitions(compage PRIVATE
  COMPAGE_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/compage"
  COMPAGE_RELATIVE_PLUGIN_DIR="${CMAKE_INSTALL_LIBDIR}/compage")
set_target_properties(compage PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME compage)
compage_target_warnings(compage)

# The command-line tool.
add_executable(compage_cli app/main.cpp app/control.cpp app/graph.cpp app/launcher.cpp app/run_lock.cpp
  app/signal_waiter.cpp)
set_target_properties(compage_cli PROPERTIES OUTPUT_NAME compage EXPORT_NAME cli)
target_link_libraries(compage_cli PRIVATE compage::compage CLI11::CLI11 nlohmann_json::nlohmann_json)

compage_target_warnings(compage_cli)
add_executable(compage::cli ALIAS compage_cli)

install(TARGETS compage compage_cli EXPORT compageTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/compage DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
