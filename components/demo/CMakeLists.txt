# The demo plugin: generator -> relay -> sink, used by configs/demo*.ini, the docs and tests.
compage_add_component(demo SOURCES generator.cpp relay.cpp sink.cpp)
