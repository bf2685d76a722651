# An enhancer plugin built out of tree against an installed AIE:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/aie/prefix
#   cmake --build build && ctest --test-dir build
#   aie plugins --plugin-path build          # it is listed
#   cmake --install build                    # into the AIE plugin directory
cmake_minimum_required(VERSION 3.18)
project(gray_world_enhancer VERSION 1.0.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(AIEPluginAPI 0.1 REQUIRED)   # AIE::plugin_sdk, aie_add_plugin()
find_package(OpenCV REQUIRED COMPONENTS core)

aie_add_plugin(gray_world SOURCES gray_world.cpp)
target_compile_options(gray_world PRIVATE -Wall -Wextra)
target_link_libraries(gray_world PRIVATE ${OpenCV_LIBS})
install(TARGETS gray_world LIBRARY DESTINATION ${AIE_PLUGIN_INSTALL_DIR})

# Unit-test the plugin in isolation with the SDK's harness (aie/sdk/testing.hpp).
enable_testing()
find_package(GTest QUIET)
if(GTest_FOUND)
  add_executable(test_gray_world test_gray_world.cpp)
  target_link_libraries(test_gray_world PRIVATE AIE::plugin_sdk ${OpenCV_LIBS} GTest::gtest_main ${CMAKE_DL_LIBS})
  target_compile_definitions(test_gray_world PRIVATE PLUGIN_FILE="$<TARGET_FILE:gray_world>")
  add_dependencies(test_gray_world gray_world)
  add_test(NAME gray_world COMMAND test_gray_world)
endif()
