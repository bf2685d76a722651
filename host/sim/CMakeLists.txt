# aie_sim: the underwater pool simulator (scene, renderer, water model,
# trajectories, sequence and classifier-set writers).
add_library(aie_sim
  src/scene.cpp
  src/renderer.cpp
  src/water.cpp
  src/trajectory.cpp
  src/simulate.cpp
  src/capture.cpp)
target_include_directories(aie_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_sim
  PUBLIC aie_camera Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE Boost::filesystem aie_json)
target_include_directories(aie_sim PUBLIC ${OpenCV_INCLUDE_DIRS})
# The renderer's inner loops call sqrt/exp per pixel; errno handling only slows them.
target_compile_options(aie_sim PRIVATE -fno-math-errno)
