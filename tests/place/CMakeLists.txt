# Tests of the place-recognition vocabulary (slam/place/).
if(NOT TARGET aie_place)
  return()
endif()

aie_add_test(test_place SOURCES test_vocabulary.cpp LIBS aie_place)
target_compile_definitions(test_place PRIVATE AIE_SHIPPED_VOCABULARY="${AIE_PLACE_VOCABULARY}")

aie_add_test(test_place_images SOURCES test_place_images.cpp
  LIBS aie_place aie_place_orb aie_slam opencv_imgcodecs opencv_imgproc Boost::filesystem)
target_compile_definitions(test_place_images PRIVATE AIE_SHIPPED_VOCABULARY="${AIE_PLACE_VOCABULARY}")

# bench_place: load, transform and score times of the shipped vocabulary. CI
# runs it very briefly (label bench).
if(TARGET benchmark::benchmark)
  add_executable(bench_place bench_place.cpp)
  target_link_libraries(bench_place PRIVATE benchmark::benchmark aie_place aie_slam opencv_imgproc)
  target_compile_definitions(bench_place PRIVATE AIE_SHIPPED_VOCABULARY="${AIE_PLACE_VOCABULARY}")
  add_test(NAME bench_place COMMAND bench_place --benchmark_min_time=0.01)
  set_tests_properties(bench_place PROPERTIES LABELS bench)
endif()

# The `aie train-vocabulary` command end to end.
aie_add_test(test_train_vocabulary_cli SOURCES test_train_vocabulary_cli.cpp
  LIBS aie_place opencv_imgcodecs opencv_imgproc Boost::filesystem LABELS e2e)
add_dependencies(test_train_vocabulary_cli aie)
