# Command-line tools of the stereo pipeline: calibration and evaluation.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)

add_executable(compage-calibrate calibrate.cpp)
target_link_libraries(compage-calibrate PRIVATE stereo::core CLI11::CLI11 ${OpenCV_LIBS})
compage_target_warnings(compage-calibrate)

add_executable(stereo-eval stereo_eval.cpp)
target_link_libraries(stereo-eval PRIVATE stereo::core stereo_pipeline_io CLI11::CLI11 ${OpenCV_LIBS})
compage_target_warnings(stereo-eval)

install(TARGETS compage-calibrate stereo-eval RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
