# The stereo pipeline's compage components (stereo.so): acquisition -> stereo -> transfer.
# The output helpers are a small static library of their own, shared with the tools.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)

add_library(stereo_pipeline_io STATIC disparity_image.cpp)
target_include_directories(stereo_pipeline_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stereo_pipeline_io PUBLIC stereo::core Eigen3::Eigen ${OpenCV_LIBS})
set_target_properties(stereo_pipeline_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
compage_target_warnings(stereo_pipeline_io)

compage_add_component(stereo
  SOURCES acquisition.cpp pair_source.cpp file_source.cpp video_source.cpp synthetic_source.cpp raw_source.cpp recorded_raw_source.cpp
          stereo_driver.cpp transfer.cpp ros_messages.cpp
  LINK stereo::core stereo_pipeline_io icom::messages fmt::fmt ${OpenCV_LIBS})
# The per-pixel helpers (lightness.hpp) are plain loops for the auto-vectoriser.
target_compile_options(stereo PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
