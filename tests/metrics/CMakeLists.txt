aie_add_test(test_metrics SOURCES test_metrics.cpp test_metrics_reference.cpp
  LIBS aie_metrics opencv_imgcodecs opencv_imgproc)
