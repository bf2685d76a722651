cmake_minimum_required(VERSION 3.18)
project(aie VERSION 0.1.0 LANGUAGES C CXX
  DESCRIPTION "Adaptive-enhancement underwater monocular visual SLAM")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # Paths relative to the source tree, so a fresh clone elsewhere (CI) hits
  # the cache that an earlier build filled.
  set(AIE_CCACHE ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=1 ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${AIE_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${AIE_CCACHE})
endif()

set(AIE_SANITIZE "" CACHE STRING "Build with a sanitizer: address, thread or empty")
if(AIE_SANITIZE)
  add_compile_options(-fsanitize=${AIE_SANITIZE} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${AIE_SANITIZE})
endif()

add_compile_options(-Wall -Wextra)
# Clang checks the locking rules written as annotations (slam/include/aie/slam/
# thread_annotations.hpp); scripts/thread-safety makes a breach an error.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_compile_options(-Wthread-safety)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(AIE_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins)
set(AIE_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/aie/plugins)
# Installed binaries find the shared contracts library relative to themselves.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d dnn)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem program_options)
find_package(Protobuf REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)

include(plugin-api/cmake/AIEPlugin.cmake)
# In-tree plugins land in build/plugins and install next to the host.
function(aie_add_builtin_plugin name)
  aie_add_plugin(${name} OUTPUT_DIRECTORY ${AIE_PLUGIN_OUTPUT_DIR} ${ARGN})
  set_target_properties(${name} PROPERTIES INSTALL_RPATH "$ORIGIN/../..")
  install(TARGETS ${name} LIBRARY DESTINATION ${AIE_PLUGIN_INSTALL_DIR})
endfunction()

enable_testing()

add_subdirectory(plugin-api)
add_subdirectory(slam)
# Plugins before host/: the host's optional parts (the classifier trainer in
# `aie`) are linked when host/cli sees their targets.
add_subdirectory(plugins)
add_subdirectory(host)
add_subdirectory(tests)

install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/aie/config)
