# aie_benchmark: `aie benchmark`, the missions over sequences the team did not
# make, N runs each, beside a reference system's stored results.
if(NOT TARGET aie_pipeline)
  aie_not_built(aie_benchmark "needs aie_pipeline, not built")
  return()
endif()
add_library(aie_benchmark STATIC src/benchmark.cpp)
target_include_directories(aie_benchmark PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_benchmark PRIVATE aie_pipeline aie_eval aie_json Boost::filesystem)
