# SUB-CLAHE: the algorithm as a small PIC library (used by the plugin, the
# tests and the benchmark) and the clahe_sub plugin module.
add_library(aie_clahe_sub_algo STATIC sub_clahe.cpp)
target_include_directories(aie_clahe_sub_algo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(aie_clahe_sub_algo PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(aie_clahe_sub_algo PUBLIC opencv_core)
set_target_properties(aie_clahe_sub_algo PROPERTIES POSITION_INDEPENDENT_CODE ON)

aie_add_builtin_plugin(clahe_sub SOURCES plugin.cpp)
target_link_libraries(clahe_sub PRIVATE aie_clahe_sub_algo opencv_imgproc)
