# aie_host_core: plugin discovery and loading (Boost.DLL), RAII instances,
# mission files, and the enhancement chain.
add_library(aie_host_core STATIC
  src/plugin_library.cpp
  src/plugin_registry.cpp
  src/plugin_instance.cpp
  src/mission.cpp
  src/enhancement_chain.cpp)
target_include_directories(aie_host_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_host_core
  PUBLIC AIE::plugin_sdk aie_proto aie_host_proto aie_json Boost::filesystem ${OpenCV_LIBS} Threads::Threads
  PRIVATE aie_metrics aie_camera aie_slam_settings ${CMAKE_DL_LIBS})
target_compile_definitions(aie_host_core PRIVATE
  AIE_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  AIE_INSTALL_CONFIG_DIR="${CMAKE_INSTALL_FULL_DATADIR}/aie/config"
  AIE_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/aie/plugins")
