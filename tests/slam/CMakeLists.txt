# Tests of the SLAM core (slam/).
if(NOT TARGET aie_slam)
  return()
endif()

add_library(aie_slam_testing STATIC synthetic_scene.cpp)
target_include_directories(aie_slam_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(aie_slam_testing PUBLIC aie_slam aie_camera opencv_core opencv_imgproc Eigen3::Eigen)

aie_add_test(test_slam_unit
  SOURCES test_orb.cpp test_two_view.cpp test_optimize.cpp test_map.cpp
          test_keyframe_policy.cpp test_pre_init_poser.cpp test_trajectory_recorder.cpp test_log.cpp
          test_keyframe_database.cpp test_sim3.cpp test_map_merge.cpp test_global_ba.cpp
  LIBS aie_slam aie_slam_testing)
target_compile_definitions(test_slam_unit PRIVATE AIE_SHIPPED_VOCABULARY="${AIE_PLACE_VOCABULARY}")

# The map-health monitor on series of keyframe statistics and on keyframes of
# a known scene.
aie_add_test(test_map_health SOURCES test_map_health.cpp LIBS aie_slam aie_slam_testing)

# The SLAM log through `aie`: --log-level on a short simulated run.
aie_add_test(test_slam_cli SOURCES test_slam_cli.cpp LIBS Boost::filesystem)
if(TARGET aie)
  add_dependencies(test_slam_cli aie)
endif()

aie_add_test(test_slam_e2e
  SOURCES test_system_e2e.cpp
  LIBS aie_slam aie_slam_testing
  LABELS e2e)

# Relocalisation after a kidnapping and a blackout (the rendered room, ~1 min).
aie_add_test(test_relocalisation_e2e
  SOURCES test_relocalisation_e2e.cpp
  LIBS aie_slam aie_slam_testing
  LABELS e2e)

# Loop closing on two laps of the room and in a corridor of look-alike places (~2 min).
aie_add_test(test_loop_closing_e2e
  SOURCES test_loop_closing_e2e.cpp
  LIBS aie_slam aie_slam_testing
  LABELS e2e)

# Map merging after a blackout on a lap of the room and a threaded merge while
# tracking goes on (ThreadSanitizer's, in scripts/sanitize); the look-alike
# corridor with a blackout merges nothing (~1 min).
aie_add_test(test_map_merging_e2e
  SOURCES test_map_merging_e2e.cpp
  LIBS aie_slam aie_slam_testing
  LABELS e2e)

# bench_slam: the figures against the issue's targets (not a pass/fail test).
add_executable(bench_slam bench_slam.cpp)
target_link_libraries(bench_slam PRIVATE aie_slam aie_slam_testing aie_camera aie_dataset aie_eval opencv_imgcodecs
  Boost::program_options Boost::filesystem)
if(TARGET aie_sim)
  target_link_libraries(bench_slam PRIVATE aie_sim)
  target_compile_definitions(bench_slam PRIVATE AIE_HAVE_SIM)
endif()

# bench_slam_steps: Google Benchmark of extraction, pose-only BA and local BA.
if(TARGET benchmark::benchmark)
  add_executable(bench_slam_steps bench_slam_steps.cpp)
  target_link_libraries(bench_slam_steps PRIVATE aie_slam aie_slam_testing benchmark::benchmark)
endif()
