# Enhancer plugins tested through the C ABI: each test loads the built .so
# with the host's loader.
aie_add_test(test_clahe_sub SOURCES test_clahe_sub.cpp
  LIBS aie_metrics aie_clahe_sub_algo aie_plugin_abi_testing opencv_imgproc)
add_dependencies(test_clahe_sub clahe_sub)

aie_add_test(test_dcp_uti SOURCES test_dcp_uti.cpp
  LIBS aie_metrics aie_plugin_abi_testing opencv_imgproc)
add_dependencies(test_dcp_uti dcp_uti)
