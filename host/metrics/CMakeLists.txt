# aie_metrics: no-reference underwater image quality metrics (UIQM, UCIQE,
# average brightness). Static with PIC so plugins (fusion) can link it.
add_library(aie_metrics STATIC src/metrics.cpp)
target_include_directories(aie_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_metrics PUBLIC opencv_core PRIVATE opencv_imgproc)
target_include_directories(aie_metrics PUBLIC ${OpenCV_INCLUDE_DIRS})
set_target_properties(aie_metrics PROPERTIES POSITION_INDEPENDENT_CODE ON)
