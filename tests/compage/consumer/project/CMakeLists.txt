# A project outside the compage source tree that builds a component against the installed
# package: what a user writes.
cmake_minimum_required(VERSION 3.25)
project(compage_consumer LANGUAGES CXX)

find_package(compage REQUIRED)
foreach(dir COMPAGE_PLUGIN_DIR ICOM_MESSAGES_IDL_DIR)  # in the installed prefix, not another package's
  if(NOT IS_DIRECTORY "${${dir}}")
    message(FATAL_ERROR "${dir} is ${${dir}}: no such folder")
  endif()
endforeach()

# Message types of its own, from IDL that includes a shipped type (docs/messages.md).
icom_add_messages(consumer_messages BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/msg
  FILES msg/consumer_msgs/msg/Greeting.idl NO_INSTALL)
compage_add_component(hello SOURCES hello.cpp LINK consumer_messages)
add_library(consumer_message_check OBJECT messages.cpp)
target_link_libraries(consumer_message_check PRIVATE consumer_messages icom::messages)
