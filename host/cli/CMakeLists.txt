# The `aie` executable: main.cpp dispatches to the cmd_*.cpp files, each of
# which registers one subcommand. Libraries are linked when their room exists.
file(GLOB AIE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(aie ${AIE_CLI_SOURCES})
target_compile_definitions(aie PRIVATE AIE_VERSION="${PROJECT_VERSION}")
foreach(lib aie_host_core aie_metrics aie_dataset aie_sim aie_eval aie_camera aie_slam)
  if(TARGET ${lib})
    target_link_libraries(aie PRIVATE ${lib})
  endif()
endforeach()
target_link_libraries(aie PRIVATE Boost::program_options Threads::Threads)
install(TARGETS aie RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
