# aie_pipeline: the main loop of `aie run` (dataset -> enhancement chain ->
# SLAM -> outputs and evaluation), as a library so tests and experiments reuse it.
if(NOT (TARGET aie_dataset AND TARGET aie_slam AND TARGET aie_eval))
  return()  # built once the rooms it joins exist
endif()
add_library(aie_pipeline STATIC src/run.cpp src/open_run.cpp src/frame_loop.cpp src/outputs.cpp)
target_include_directories(aie_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_pipeline PUBLIC aie_eval PRIVATE aie_host_core aie_dataset aie_slam aie_camera)
