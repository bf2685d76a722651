# aie_slam_settings: a mission's slam { } onto the SLAM core's Config, every
# key with its range in one table, for the mission check (host/core) and the
# run (host/pipeline) alike. Config is a header: its folder, not the SLAM
# library, so that host/core does not link the SLAM.
add_library(aie_slam_settings STATIC src/slam_settings.cpp)
target_include_directories(aie_slam_settings PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  $<TARGET_PROPERTY:aie_slam,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(aie_slam_settings PUBLIC aie_host_proto PRIVATE aie_camera)
