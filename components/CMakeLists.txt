# Component plugins shipped with compage; each lands in <build>/lib/compage/<name>.so.
add_subdirectory(demo)      # generator -> relay -> sink: the tests and docs use it
add_subdirectory(examples)  # the components of docs/components.md
if(COMPAGE_BUILD_STEREO)
  add_subdirectory(stereo)  # the stereo pipeline: stereo_core, the stereo plugin, its tools
endif()
