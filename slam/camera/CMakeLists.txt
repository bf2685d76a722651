# aie_camera: pinhole camera with OpenCV radial-tangential distortion and
# ORB-SLAM3-style YAML calibration files, with their ORBextractor and resize keys.
add_library(aie_camera src/pinhole_camera.cpp src/orbslam_settings.cpp)
target_include_directories(aie_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_camera PUBLIC Eigen3::Eigen PRIVATE ${OpenCV_LIBS})
