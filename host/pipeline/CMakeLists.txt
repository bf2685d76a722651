# aie_pipeline: the main loop of `aie run` (dataset -> enhancement chain ->
# SLAM -> outputs and evaluation), as a library so tests and experiments reuse it.
set(missing "")
foreach(t aie_dataset aie_slam aie_slam_io aie_eval)
  if(NOT TARGET ${t})
    list(APPEND missing ${t})
  endif()
endforeach()
if(missing)
  list(JOIN missing ", " missing)
  aie_not_built(aie_pipeline "needs ${missing}, not built")
  return()
endif()
add_library(aie_pipeline STATIC src/run.cpp src/open_run.cpp src/frame_loop.cpp src/outputs.cpp src/output_files.cpp
  src/stop_signals.cpp)
target_include_directories(aie_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_pipeline PUBLIC aie_eval PRIVATE aie_host_core aie_isolation aie_slam_settings aie_dataset aie_slam aie_slam_io aie_camera)
