# AquaVisNet classifier tests (issue 6). The training test is built only
# with libtorch.
aie_add_test(test_aquavisnet_model
  SOURCES test_aquavisnet_model.cpp
  LIBS aie_aquavisnet_core opencv_dnn opencv_imgcodecs)

aie_add_test(test_aquavisnet_plugin
  SOURCES test_aquavisnet_plugin.cpp
  LIBS aie_aquavisnet_core aie_plugin_abi_testing Boost::filesystem opencv_imgcodecs)
add_dependencies(test_aquavisnet_plugin aquavisnet)
if(TARGET aie_sim)
  target_link_libraries(test_aquavisnet_plugin PRIVATE aie_sim)
  target_compile_definitions(test_aquavisnet_plugin PRIVATE AQV_HAVE_SIM=1)
endif()

if(TARGET aie_aquavisnet_train)
  aie_add_test(test_aquavisnet_train
    SOURCES test_aquavisnet_train.cpp
    LIBS aie_aquavisnet_train aie_plugin_abi_testing Boost::filesystem opencv_dnn opencv_imgcodecs)
  add_dependencies(test_aquavisnet_train aquavisnet)
endif()

if(TARGET benchmark::benchmark)
  add_executable(bench_aquavisnet bench_aquavisnet.cpp)
  target_link_libraries(bench_aquavisnet PRIVATE aie_aquavisnet_core aie_plugin_abi_testing Boost::filesystem
    benchmark::benchmark opencv_dnn)
  target_compile_definitions(bench_aquavisnet PRIVATE AIE_PLUGIN_DIR="${AIE_PLUGIN_OUTPUT_DIR}")
  add_dependencies(bench_aquavisnet aquavisnet)
endif()

aie_add_test(test_aquavisnet_real
  SOURCES test_aquavisnet_real.cpp
  LIBS aie_aquavisnet_core aie_plugin_abi_testing Boost::filesystem opencv_imgcodecs
  LABELS e2e)
add_dependencies(test_aquavisnet_real aquavisnet)

aie_add_test(test_aquavisnet_cli
  SOURCES test_aquavisnet_cli.cpp
  LIBS aie_aquavisnet_core opencv_imgcodecs
  LABELS e2e)
add_dependencies(test_aquavisnet_cli aie aquavisnet)
