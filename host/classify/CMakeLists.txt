# aie_classify: `aie classify`, a classifier plugin over image files, with
# the accuracy and confusion matrix for a folder of class subfolders.
add_library(aie_classify STATIC src/classify.cpp)
target_include_directories(aie_classify PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_classify
  PUBLIC aie_proto opencv_core
  PRIVATE aie_dataset aie_json Boost::filesystem opencv_imgcodecs)
