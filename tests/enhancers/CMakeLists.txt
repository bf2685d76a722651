# Enhancer plugins tested through the C ABI: each test dlopens the built .so.
aie_add_test(test_clahe_sub SOURCES test_clahe_sub.cpp
  LIBS aie_metrics aie_clahe_sub_algo aie_proto opencv_imgproc ${CMAKE_DL_LIBS})
add_dependencies(test_clahe_sub clahe_sub)
target_include_directories(test_clahe_sub PRIVATE ${PROJECT_SOURCE_DIR}/plugin-api/include)

aie_add_test(test_dcp_uti SOURCES test_dcp_uti.cpp
  LIBS aie_metrics aie_proto opencv_imgproc ${CMAKE_DL_LIBS})
add_dependencies(test_dcp_uti dcp_uti)
target_include_directories(test_dcp_uti PRIVATE ${PROJECT_SOURCE_DIR}/plugin-api/include)
