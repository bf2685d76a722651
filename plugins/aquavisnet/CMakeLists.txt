# AquaVisNet: the environment classifier (paper, Section 3).
#   aie_aquavisnet_core   ONNX writer/reader, labelled-folder datasets (no libtorch)
#   aie_aquavisnet_load   the plugin's model loader and its checks (shared with tests/fuzz)
#   aquavisnet            the inference plugin (OpenCV DNN; no libtorch at run time)
#   aie_aquavisnet_train  training with libtorch, only when Torch is found

# Our own copy of the ONNX schema subset (see proto/aie_onnx_subset.proto).
set(AQV_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/proto)
file(MAKE_DIRECTORY ${AQV_PROTO_OUT})
add_custom_command(
  OUTPUT ${AQV_PROTO_OUT}/aie_onnx_subset.pb.cc ${AQV_PROTO_OUT}/aie_onnx_subset.pb.h
  COMMAND protobuf::protoc --cpp_out=${AQV_PROTO_OUT} -I ${CMAKE_CURRENT_SOURCE_DIR}/proto
          ${CMAKE_CURRENT_SOURCE_DIR}/proto/aie_onnx_subset.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/proto/aie_onnx_subset.proto protobuf::protoc
  COMMENT "protoc aie_onnx_subset.proto")
set_source_files_properties(${AQV_PROTO_OUT}/aie_onnx_subset.pb.cc PROPERTIES COMPILE_OPTIONS "-w")

add_library(aie_aquavisnet_core STATIC
  src/onnx_io.cpp
  src/dataset.cpp
  src/report.cpp
  ${AQV_PROTO_OUT}/aie_onnx_subset.pb.cc)
target_include_directories(aie_aquavisnet_core
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${AQV_PROTO_OUT})
target_link_libraries(aie_aquavisnet_core PUBLIC ${OpenCV_LIBS} protobuf::libprotobuf)

# How the plugin reads a user's model file and refuses what is not an
# AquaVisNet: a library of its own, so that the fuzz target runs the same code.
# No generated Protobuf code in it: the plugin is unloaded and loaded again,
# and a generated file registers itself once per process.
add_library(aie_aquavisnet_load STATIC src/load_model.cpp src/onnx_check.cpp)
target_include_directories(aie_aquavisnet_load PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${OpenCV_INCLUDE_DIRS})
target_link_libraries(aie_aquavisnet_load PUBLIC opencv_core opencv_dnn)
set_target_properties(aie_aquavisnet_load PROPERTIES POSITION_INDEPENDENT_CODE ON)

aie_add_builtin_plugin(aquavisnet SOURCES aquavisnet_plugin.cpp)
target_include_directories(aquavisnet PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aquavisnet PRIVATE aie_aquavisnet_load opencv_core opencv_imgproc opencv_dnn ${CMAKE_DL_LIBS})

# The shipped model travels with the plugin: build/plugins/models/ and
# <libdir>/aie/plugins/models/, where the plugin looks by default.
set(AQV_SHIPPED_MODEL ${CMAKE_CURRENT_SOURCE_DIR}/models/aquavisnet.onnx)
if(EXISTS ${AQV_SHIPPED_MODEL})
  add_custom_command(
    OUTPUT ${AIE_PLUGIN_OUTPUT_DIR}/models/aquavisnet.onnx
    COMMAND ${CMAKE_COMMAND} -E make_directory ${AIE_PLUGIN_OUTPUT_DIR}/models
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${AQV_SHIPPED_MODEL} ${AIE_PLUGIN_OUTPUT_DIR}/models/aquavisnet.onnx
    DEPENDS ${AQV_SHIPPED_MODEL}
    COMMENT "copy the shipped AquaVisNet model next to the plugin")
  add_custom_target(aquavisnet_model ALL DEPENDS ${AIE_PLUGIN_OUTPUT_DIR}/models/aquavisnet.onnx)
  add_dependencies(aquavisnet aquavisnet_model)
  install(FILES ${AQV_SHIPPED_MODEL} DESTINATION ${AIE_PLUGIN_INSTALL_DIR}/models)
endif()

find_package(Torch QUIET)
if(Torch_FOUND)
  # libtorch is confined to src/train.cpp: it compiles slowly.
  add_library(aie_aquavisnet_train STATIC src/train.cpp)
  target_link_libraries(aie_aquavisnet_train PUBLIC aie_aquavisnet_core PRIVATE ${TORCH_LIBRARIES})
  message(STATUS "aquavisnet: libtorch found, building aie_aquavisnet_train (host/cli links it into aie)")
else()
  message(STATUS "aquavisnet: libtorch not found, `aie train-classifier` will be unavailable")
endif()
