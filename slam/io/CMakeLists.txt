# aie_slam_io: map files, the whole atlas of a run saved and loaded
# (aie run --save-map / --load-map). Protobuf stays out of the core: this
# library links aie_slam and protobuf, the core links neither this nor it.
set(out ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${out})
add_custom_command(
  OUTPUT ${out}/map_file.pb.cc ${out}/map_file.pb.h
  COMMAND protobuf::protoc --cpp_out=${out} -I ${CMAKE_CURRENT_SOURCE_DIR}/proto
          ${CMAKE_CURRENT_SOURCE_DIR}/proto/map_file.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/proto/map_file.proto protobuf::protoc
  COMMENT "protoc map_file.proto")
add_library(aie_slam_io_proto STATIC ${out}/map_file.pb.cc)
# Generated code is not ours to keep warning-free.
target_compile_options(aie_slam_io_proto PRIVATE -w)
set_target_properties(aie_slam_io_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(aie_slam_io_proto PUBLIC ${out})
target_link_libraries(aie_slam_io_proto PUBLIC protobuf::libprotobuf)

add_library(aie_slam_io STATIC src/map_file.cpp src/atlas_proto.cpp)
target_include_directories(aie_slam_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_slam_io PUBLIC aie_slam PRIVATE aie_slam_io_proto opencv_core)
