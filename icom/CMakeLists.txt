# icom: typed PUSH-PULL, PUB-SUB and REQ-REP over inproc, shm and DDS transports.
# Usable on its own: depends on Threads and (privately) Cyclone DDS.
find_package(CycloneDDS REQUIRED)   # Debian: cyclonedds-dev (libddsc), cyclonedds-tools (idlc)

# Wire types, generated at build time. NO_TYPE_INFO (idlc -t): no XTypes type information in
# the descriptors. Debian's idlc 0.10.2 emits type objects that newer Cyclone releases (the
# PyPI cyclonedds 11.x used by ROS 2 tooling and our interop test) reject as "invalid type
# object", after which nothing matches; without type information endpoints match by type
# name, which is what ROS 2 interop needs (tests/dds/ros2_interop_test.py decides).
idlc_generate(TARGET icom_dds_types FILES idl/icom_dds.idl idl/ros2_image.idl NO_TYPE_INFO)

add_library(icom SHARED
  src/channel/channel.cpp
  src/channel/transport.cpp
  src/channel/wait.cpp
  src/dds/cyclone_domain.cpp
  src/dds/decode.cpp
  src/dds/envelope_format.cpp
  src/dds/envelope_serdata.cpp
  src/dds/participant.cpp
  src/dds/receive_sockets.cpp
  src/dds/recycler.cpp
  src/dds/ros2_image_format.cpp
  src/dds/router.cpp
  src/dds/slot_pool.cpp
  src/dds/transport.cpp
  src/dds/undecodable.cpp
  src/dds/wire_format.cpp
  src/domain.cpp
  src/futex.cpp
  src/idl/dynamic.cpp
  src/idl/registry.cpp
  src/idl/type_info.cpp
  src/inproc/transport.cpp
  src/process_identity.cpp
  src/result.cpp
  src/shm/directory.cpp
  src/shm/segment.cpp
  src/shm/transport.cpp
  src/topic_options.cpp
  src/units.cpp
)
add_library(icom::icom ALIAS icom)
target_include_directories(icom PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Private headers are named from src/ ("dds/transport.hpp"), also by files in its folders.
target_include_directories(icom PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(icom PUBLIC Threads::Threads PRIVATE rt CycloneDDS::ddsc icom_dds_types)
target_compile_features(icom PUBLIC cxx_std_20)
set_target_properties(icom PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME icom)
compage_target_warnings(icom)

install(TARGETS icom EXPORT compageTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/icom DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# One minimal program per pattern; built in every configuration so they stay compiling.
foreach(example pub_sub push_pull req_rep)
  add_executable(icom_example_${example} examples/${example}.cpp)
  target_link_libraries(icom_example_${example} PRIVATE icom::icom)
  compage_target_warnings(icom_example_${example})
endforeach()

# Generated message types (issue 16): the idlc plugin, then the shipped ROS 2 messages.
add_subdirectory(idlc)
add_subdirectory(msg)
