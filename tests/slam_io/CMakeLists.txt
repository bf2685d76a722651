# Map files (slam/io): round trip of a real run's atlas and the refusals.
if(NOT TARGET aie_slam_io OR NOT TARGET aie_slam_testing)
  return()
endif()
aie_add_test(test_map_file SOURCES test_map_file.cpp LIBS aie_slam_io aie_slam aie_slam_testing Boost::filesystem)
