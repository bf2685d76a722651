# aie_eval: trajectory formats (TUM, KITTI, EuRoC CSV) and evaluation (ATE, RPE,
# coverage) with evo's definitions, the same-place check of loops and merges
# against the truth, plus result plots.
add_library(aie_eval src/trajectory.cpp src/evaluate.cpp src/same_place.cpp src/plot.cpp)
target_include_directories(aie_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_eval PUBLIC Eigen3::Eigen PRIVATE aie_json ${OpenCV_LIBS})
target_include_directories(aie_eval PRIVATE ${OpenCV_INCLUDE_DIRS})
