# Component plugins shipped with compage; each lands in <build>/lib/compage/<name>.so.
add_subdirectory(demo)
add_subdirectory(stereo)
