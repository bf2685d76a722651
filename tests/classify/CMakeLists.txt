if(TARGET aie_classify)
  aie_add_test(test_classify SOURCES test_classify.cpp LIBS aie_classify Boost::filesystem opencv_imgcodecs)
endif()
