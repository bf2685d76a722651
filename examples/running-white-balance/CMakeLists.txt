# A temporal enhancer plugin built out of tree against an installed AIE:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/aie/prefix
#   cmake --build build && ctest --test-dir build
#   aie plugins --plugin-path build          # it is listed
#   cmake --install build                    # into the AIE plugin directory
cmake_minimum_required(VERSION 3.18)
project(running_white_balance VERSION 1.0.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(AIEPluginAPI 0.1 REQUIRED)   # AIE::plugin_sdk, aie_add_plugin()
find_package(OpenCV REQUIRED COMPONENTS core)

aie_add_plugin(running_white_balance SOURCES running_white_balance.cpp)
target_compile_options(running_white_balance PRIVATE -Wall -Wextra)
target_link_libraries(running_white_balance PRIVATE ${OpenCV_LIBS})
install(TARGETS running_white_balance LIBRARY DESTINATION ${AIE_PLUGIN_INSTALL_DIR})

# Unit-test the plugin in isolation with the SDK's harness (aie/sdk/testing.hpp).
enable_testing()
find_package(GTest QUIET)
if(GTest_FOUND)
  add_executable(test_running_white_balance test_running_white_balance.cpp)
  target_compile_options(test_running_white_balance PRIVATE -Wall -Wextra)
  target_link_libraries(test_running_white_balance PRIVATE AIE::plugin_sdk ${OpenCV_LIBS} GTest::gtest_main
    ${CMAKE_DL_LIBS})
  target_compile_definitions(test_running_white_balance PRIVATE PLUGIN_FILE="$<TARGET_FILE:running_white_balance>")
  add_dependencies(test_running_white_balance running_white_balance)
  add_test(NAME running_white_balance COMMAND test_running_white_balance)
endif()
