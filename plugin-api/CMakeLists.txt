# plugin-api: the C ABI header, the Protobuf contracts (one shared library
# that the host and every plugin link: compiled into both, Protobuf aborts
# with "File already exists in database"), and the header-only C++ SDK.

set(AIE_PROTOS params plugin frame plan)
set(AIE_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/proto)
file(MAKE_DIRECTORY ${AIE_PROTO_OUT})
set(AIE_PROTO_SRCS)
set(AIE_PROTO_HDRS)
foreach(p ${AIE_PROTOS})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/proto/${p}.proto)
  add_custom_command(
    OUTPUT ${AIE_PROTO_OUT}/${p}.pb.cc ${AIE_PROTO_OUT}/${p}.pb.h
    COMMAND protobuf::protoc --cpp_out=${AIE_PROTO_OUT} -I ${CMAKE_CURRENT_SOURCE_DIR}/proto ${src}
    DEPENDS ${src} protobuf::protoc
    COMMENT "protoc ${p}.proto")
  list(APPEND AIE_PROTO_SRCS ${AIE_PROTO_OUT}/${p}.pb.cc)
  list(APPEND AIE_PROTO_HDRS ${AIE_PROTO_OUT}/${p}.pb.h)
endforeach()

add_library(aie_proto SHARED ${AIE_PROTO_SRCS})
add_library(AIE::proto ALIAS aie_proto)
# Generated code is not ours to keep warning-free.
target_compile_options(aie_proto PRIVATE -w)
target_include_directories(aie_proto PUBLIC
  $<BUILD_INTERFACE:${AIE_PROTO_OUT}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/aie/proto>)
target_link_libraries(aie_proto PUBLIC protobuf::libprotobuf)
set_target_properties(aie_proto PROPERTIES EXPORT_NAME proto
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

add_library(aie_plugin_sdk INTERFACE)
add_library(AIE::plugin_sdk ALIAS aie_plugin_sdk)
target_include_directories(aie_plugin_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(aie_plugin_sdk INTERFACE aie_proto)
set_target_properties(aie_plugin_sdk PROPERTIES EXPORT_NAME plugin_sdk)

install(TARGETS aie_proto aie_plugin_sdk EXPORT AIEPluginAPITargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/aie DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${AIE_PROTO_HDRS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/aie/proto)
install(DIRECTORY proto/ DESTINATION ${CMAKE_INSTALL_DATADIR}/aie/proto FILES_MATCHING PATTERN "*.proto")
install(EXPORT AIEPluginAPITargets NAMESPACE AIE:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/AIEPluginAPI)

include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/AIEPluginAPIConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/AIEPluginAPIConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/AIEPluginAPI
  PATH_VARS CMAKE_INSTALL_LIBDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/AIEPluginAPIConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/AIEPluginAPIConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/AIEPluginAPIConfigVersion.cmake
  cmake/AIEPlugin.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/AIEPluginAPI)
