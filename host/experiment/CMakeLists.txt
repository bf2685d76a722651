# aie_experiment: `aie experiment`, the comparison on simulated sequences
# (every condition x every mission), the README's results table.
if(NOT TARGET aie_pipeline)
  aie_not_built(aie_experiment "needs aie_pipeline, not built")
  return()
endif()
# nlohmann_json (scripts/setup installs it) reads an experiment's results
# back (judge_experiment).
find_package(nlohmann_json 3 QUIET)
if(NOT nlohmann_json_FOUND)
  aie_not_built(aie_experiment "needs nlohmann_json (nlohmann-json3-dev)")
  return()
endif()
add_library(aie_experiment STATIC src/experiment.cpp)
target_include_directories(aie_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_experiment PUBLIC aie_pipeline aie_eval PRIVATE aie_sim aie_camera aie_json Boost::filesystem
  nlohmann_json::nlohmann_json)
