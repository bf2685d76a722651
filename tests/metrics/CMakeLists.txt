aie_add_test(test_metrics SOURCES test_metrics.cpp test_metrics_reference.cpp
  LIBS aie_metrics opencv_imgcodecs opencv_imgproc)

# The `aie metrics` and `aie enhance-tables` commands end to end.
aie_add_test(test_cli_metrics SOURCES test_cli_metrics.cpp
  LIBS aie_metrics opencv_imgcodecs Boost::filesystem LABELS e2e)
add_dependencies(test_cli_metrics aie clahe_sub dcp_uti)
