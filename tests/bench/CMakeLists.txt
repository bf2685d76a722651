# bench_enhance: speed of SUB-CLAHE, DCP-UTI and the metric set on 640x480
# BGR, one core, next to OpenCV's CLAHE. CI runs it very briefly (label bench).
if(TARGET benchmark::benchmark)
  add_executable(bench_enhance bench_enhance.cpp)
  target_link_libraries(bench_enhance PRIVATE benchmark::benchmark aie_metrics aie_clahe_sub_algo
    aie_dcp_uti_algo opencv_core opencv_imgproc)
  add_test(NAME bench_enhance COMMAND bench_enhance --benchmark_min_time=0.01)
  set_tests_properties(bench_enhance PROPERTIES LABELS bench)
endif()

# bench_pipeline: the front end's time per frame (classifier + assessment +
# plan + enhancers) of a candidate mission or model against a baseline, run
# interleaved in one process, as a ratio, with the peak RSS. CI runs it on a
# few simulated frames (label bench).
add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE aie_host_core Boost::program_options opencv_imgcodecs opencv_videoio)
if(TARGET aie_sim)
  target_link_libraries(bench_pipeline PRIVATE aie_sim)
  target_compile_definitions(bench_pipeline PRIVATE AIE_HAVE_SIM)
endif()
add_dependencies(bench_pipeline fusion clahe_sub dcp_uti)
if(TARGET aquavisnet)
  add_dependencies(bench_pipeline aquavisnet)
endif()
add_test(NAME bench_pipeline COMMAND bench_pipeline --frames 4 --rounds 1)
set_tests_properties(bench_pipeline PROPERTIES LABELS bench)

# bench_map_file: a map file's size, load (decode, adopt) and save times
# (slam/io). CI runs it once on the fuzz seed (label bench).
if(TARGET aie_slam_io)
  add_executable(bench_map_file bench_map_file.cpp)
  target_link_libraries(bench_map_file PRIVATE aie_slam_io aie_slam)
  add_test(NAME bench_map_file
    COMMAND bench_map_file ${PROJECT_SOURCE_DIR}/tests/fixtures/maps/two_keyframes.aiemap --rounds 1)
  set_tests_properties(bench_map_file PROPERTIES LABELS bench)
endif()

# bench_place_second_lap: place recognition on the second lap of a simulated
# loop against a database of the first lap's keyframes (the share of frames
# whose top-ranked keyframe is the true revisited one). CI runs it on a short
# fast render (label bench); the figures are in docs/experiments.
if(TARGET aie_sim AND TARGET aie_slam AND TARGET aie_clahe_sub_algo)
  add_executable(bench_place_second_lap bench_place_second_lap.cpp)
  target_link_libraries(bench_place_second_lap PRIVATE aie_slam aie_dataset aie_eval aie_sim aie_camera aie_clahe_sub_algo Boost::program_options
    opencv_imgcodecs opencv_imgproc)
  target_compile_definitions(bench_place_second_lap PRIVATE AIE_HAVE_SIM
    AIE_SHIPPED_VOCABULARY="${AIE_PLACE_VOCABULARY}")
  add_test(NAME bench_place_second_lap
    COMMAND bench_place_second_lap --simulate ${CMAKE_CURRENT_BINARY_DIR}/place_second_lap_smoke_180_1.5 --frames 180 --speed 1.5)
  set_tests_properties(bench_place_second_lap PROPERTIES LABELS bench)
endif()

# reverse_sequence: a benchmark sequence played backwards as a TUM folder
# (another trajectory over the same renders); a measuring tool, not a test.
if(TARGET aie_benchmark)
  add_executable(reverse_sequence reverse_sequence.cpp)
  target_link_libraries(reverse_sequence PRIVATE aie_benchmark aie_dataset aie_eval Boost::program_options
    opencv_imgcodecs)
  aie_add_test(test_reverse_sequence SOURCES test_reverse_sequence.cpp LIBS aie_eval opencv_core opencv_imgcodecs)
  target_compile_definitions(test_reverse_sequence PRIVATE REVERSE_SEQUENCE_EXE="$<TARGET_FILE:reverse_sequence>")
  add_dependencies(test_reverse_sequence reverse_sequence)
endif()
