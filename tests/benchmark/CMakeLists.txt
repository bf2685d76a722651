if(NOT TARGET aie_benchmark)
  return()
endif()
aie_add_test(test_benchmark SOURCES test_benchmark.cpp LIBS aie_benchmark Boost::filesystem)
# `aie benchmark` end to end on one shared sequence (short): the CI version of
# the README's benchmark table.
aie_add_test(test_benchmark_e2e SOURCES test_benchmark_e2e.cpp LIBS aie_benchmark Boost::filesystem LABELS e2e)
add_dependencies(test_benchmark_e2e aie aquavisnet fusion clahe_sub dcp_uti)
