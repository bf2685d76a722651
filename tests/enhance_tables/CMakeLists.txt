if(TARGET aie_enhance_tables)
  aie_add_test(test_enhance_tables SOURCES test_enhance_tables.cpp
    LIBS aie_enhance_tables aie_metrics Boost::filesystem opencv_imgcodecs opencv_imgproc)
  add_dependencies(test_enhance_tables clahe_sub dcp_uti)
endif()
