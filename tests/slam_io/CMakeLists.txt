# Map files (slam/io): the refusals and the fuzz seed on a small atlas (unit),
# the round trip of a real run's atlas on the rendered room (e2e).
if(NOT TARGET aie_slam_io OR NOT TARGET aie_slam_testing)
  return()
endif()
aie_add_test(test_map_file SOURCES test_map_file.cpp LIBS aie_slam_io aie_slam Boost::filesystem)
aie_add_test(test_map_file_e2e SOURCES test_map_file_e2e.cpp
  LIBS aie_slam_io aie_slam aie_slam_testing Boost::filesystem LABELS e2e)
