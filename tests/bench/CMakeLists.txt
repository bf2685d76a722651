# bench_enhance: speed of SUB-CLAHE, DCP-UTI and the metric set on 640x480
# BGR, one core, next to OpenCV's CLAHE. CI runs it very briefly (label bench).
if(TARGET benchmark::benchmark)
  add_executable(bench_enhance bench_enhance.cpp)
  target_link_libraries(bench_enhance PRIVATE benchmark::benchmark aie_metrics aie_clahe_sub_algo
    aie_dcp_uti_algo opencv_core opencv_imgproc)
  add_test(NAME bench_enhance COMMAND bench_enhance --benchmark_min_time=0.01)
  set_tests_properties(bench_enhance PROPERTIES LABELS bench)
endif()
