# DCP-UTI: the algorithm as a small PIC library (used by the plugin, the
# tests and the benchmark) and the dcp_uti plugin module.
add_library(aie_dcp_uti_algo STATIC dcp_uti.cpp)
target_include_directories(aie_dcp_uti_algo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(aie_dcp_uti_algo PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(aie_dcp_uti_algo PUBLIC opencv_core PRIVATE opencv_imgproc)
set_target_properties(aie_dcp_uti_algo PROPERTIES POSITION_INDEPENDENT_CODE ON)

aie_add_builtin_plugin(dcp_uti SOURCES plugin.cpp)
target_link_libraries(dcp_uti PRIVATE aie_dcp_uti_algo opencv_imgproc)
