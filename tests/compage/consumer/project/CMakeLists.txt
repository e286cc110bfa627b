# A project outside the compage source tree that builds a component against the installed
# package: what a user writes.
cmake_minimum_required(VERSION 3.25)
project(compage_consumer LANGUAGES CXX)

find_package(compage REQUIRED)
compage_add_component(hello SOURCES hello.cpp)
