# aie_place: the bag-of-binary-words vocabulary for place recognition
# (training, transform, scoring, its file formats). It works on descriptors
# only and links nothing of aie_slam, so that aie_slam can link it.
add_library(aie_place src/vocabulary.cpp src/vocabulary_file.cpp src/train.cpp)
target_include_directories(aie_place PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_place PUBLIC opencv_core PRIVATE Threads::Threads)
# Hamming distances are popcounts; without this flag x86-64 GCC calls a
# library routine for each one.
include(CheckCXXCompilerFlag)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  check_cxx_compiler_flag(-mpopcnt AIE_HAVE_MPOPCNT)
  if(AIE_HAVE_MPOPCNT)
    target_compile_options(aie_place PRIVATE -mpopcnt)
  endif()
endif()

# The vocabulary shipped with the system, for the tests and installs.
set(AIE_PLACE_VOCABULARY ${CMAKE_CURRENT_SOURCE_DIR}/vocabulary/orb_k10_L5.aievoc CACHE INTERNAL "")
if(EXISTS ${AIE_PLACE_VOCABULARY})
  install(FILES ${AIE_PLACE_VOCABULARY} DESTINATION ${CMAKE_INSTALL_DATADIR}/aie/vocabulary)
endif()

# aie_place_orb: ORB descriptors of image files for training, with the SLAM
# core's own extractor; separate so that aie_place itself needs no aie_slam.
add_library(aie_place_orb orb/src/orb_training.cpp)
target_include_directories(aie_place_orb PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/orb/include)
target_link_libraries(aie_place_orb PUBLIC aie_place aie_slam PRIVATE opencv_imgcodecs opencv_imgproc Threads::Threads)
