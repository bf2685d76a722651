# One folder per area; each adds its own GoogleTest executables.
include(GoogleTest)
# The tests read the JSON the tools write with a real parser (host/json only writes).
find_package(nlohmann_json 3 REQUIRED)
# Tests that drive a built plugin through its C ABI (common/plugin_abi.hpp),
# loaded by the host's loader.
add_library(aie_plugin_abi_testing INTERFACE)
target_include_directories(aie_plugin_abi_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(aie_plugin_abi_testing INTERFACE aie_host_core)
set(AIE_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
  "Real images and trajectories used by some tests (skipped when absent)")

# aie_add_test(<name> SOURCES ... LIBS ... [LABELS ...])
function(aie_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main Threads::Threads
    nlohmann_json::nlohmann_json)
  target_compile_definitions(${name} PRIVATE
    AIE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AIE_BINARY_DIR="${PROJECT_BINARY_DIR}"
    AIE_PLUGIN_DIR="${AIE_PLUGIN_OUTPUT_DIR}"
    AIE_SHARED_DATA_DIR="${AIE_SHARED_DATA_DIR}")
  set(labels unit)
  if(ARG_LABELS)
    set(labels ${ARG_LABELS})
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS "${labels}" ENVIRONMENT "AIE_PLUGIN_PATH=")
endfunction()

file(GLOB AIE_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT AIE_TEST_DIRS)
foreach(d ${AIE_TEST_DIRS})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
