# aie_enhance_tables: `aie enhance-tables`, the paper's Tables 2 and 3 (means
# of UCIQE and UIQM per enhancement method) over folders of real images.
add_library(aie_enhance_tables STATIC src/enhance_tables.cpp)
target_include_directories(aie_enhance_tables PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_enhance_tables
  PUBLIC aie_host_core
  PRIVATE aie_metrics aie_dataset aie_json Boost::filesystem opencv_imgcodecs opencv_imgproc)
