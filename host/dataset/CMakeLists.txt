# aie_dataset: sequence readers (TUM folder, EuRoC ASL, image folder, video)
# with their optional ground truth and camera.yaml.
add_library(aie_dataset src/sequence.cpp)
target_include_directories(aie_dataset PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${OpenCV_INCLUDE_DIRS})
target_link_libraries(aie_dataset PUBLIC aie_camera aie_eval ${OpenCV_LIBS} PRIVATE Boost::filesystem)
