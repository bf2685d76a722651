# aie_host_proto: the host's own Protobuf messages (mission.proto, the
# mission file's schema). They import the plugin contracts (params, plan) but
# are no part of them: no plugin sees a mission, so the installed plugin-api
# stays the contract alone (plugin-api/README.md, "The messages a plugin sees").
set(out ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${out})
add_custom_command(
  OUTPUT ${out}/mission.pb.cc ${out}/mission.pb.h
  COMMAND protobuf::protoc --cpp_out=${out} -I ${CMAKE_CURRENT_SOURCE_DIR} -I ${PROJECT_SOURCE_DIR}/plugin-api/proto
          ${CMAKE_CURRENT_SOURCE_DIR}/mission.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mission.proto protobuf::protoc
  COMMENT "protoc mission.proto")
add_library(aie_host_proto STATIC ${out}/mission.pb.cc)
# Generated code is not ours to keep warning-free.
target_compile_options(aie_host_proto PRIVATE -w)
set_target_properties(aie_host_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(aie_host_proto PUBLIC ${out})
target_link_libraries(aie_host_proto PUBLIC aie_proto)
