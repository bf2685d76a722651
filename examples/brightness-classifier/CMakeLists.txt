# A classifier plugin built out of tree against an installed AIE:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/aie/prefix
#   cmake --build build && ctest --test-dir build
#   aie plugins --plugin-path build          # it is listed
#   cmake --install build                    # into the AIE plugin directory
cmake_minimum_required(VERSION 3.18)
project(brightness_classifier VERSION 1.0.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(AIEPluginAPI 0.1 REQUIRED)   # AIE::plugin_sdk, aie_add_plugin()
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

aie_add_plugin(brightness_classifier SOURCES brightness_classifier.cpp)
target_compile_options(brightness_classifier PRIVATE -Wall -Wextra)
target_link_libraries(brightness_classifier PRIVATE ${OpenCV_LIBS})
install(TARGETS brightness_classifier LIBRARY DESTINATION ${AIE_PLUGIN_INSTALL_DIR})

# Unit-test the plugin in isolation with the SDK's harness (aie/sdk/testing.hpp).
enable_testing()
find_package(GTest QUIET)
if(GTest_FOUND)
  add_executable(test_brightness_classifier test_brightness_classifier.cpp)
  target_compile_options(test_brightness_classifier PRIVATE -Wall -Wextra)
  target_link_libraries(test_brightness_classifier PRIVATE AIE::plugin_sdk ${OpenCV_LIBS} GTest::gtest_main
    ${CMAKE_DL_LIBS})
  target_compile_definitions(test_brightness_classifier PRIVATE PLUGIN_FILE="$<TARGET_FILE:brightness_classifier>")
  add_dependencies(test_brightness_classifier brightness_classifier)
  add_test(NAME brightness_classifier COMMAND test_brightness_classifier)
endif()
