aie_add_test(test_sim SOURCES test_sim.cpp LIBS aie_sim aie_camera aie_metrics Boost::filesystem ${OpenCV_LIBS})
aie_add_test(test_sim_cli_e2e SOURCES test_sim_cli_e2e.cpp LIBS Boost::filesystem LABELS e2e)
if(TARGET aie)
  add_dependencies(test_sim_cli_e2e aie)
endif()
# bench_sim: frames/s of 640x480 rendering per condition. CI runs it briefly (label bench).
if(TARGET benchmark::benchmark)
  add_executable(bench_sim bench_sim.cpp)
  target_link_libraries(bench_sim PRIVATE aie_sim benchmark::benchmark)
  add_test(NAME bench_sim COMMAND bench_sim --benchmark_min_time=0.01)
  set_tests_properties(bench_sim PROPERTIES LABELS bench)
endif()

# sim_frame_stats: frame statistics (contrast, black level, dark channel,
# noise, colour) of the simulator's frames against other footage, after an
# optional codec or colour transformation; a measuring tool, not a test.
add_executable(sim_frame_stats sim_frame_stats.cpp)
target_link_libraries(sim_frame_stats PRIVATE aie_metrics Boost::program_options opencv_core opencv_imgproc
  opencv_imgcodecs opencv_videoio)
