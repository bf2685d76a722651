# Fixture plugins live outside build/plugins so `aie plugins` never lists them.
set(AIE_FIXTURE_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixture-plugins)
foreach(f test_invert test_classifier test_fusion)
  aie_add_plugin(${f} OUTPUT_DIRECTORY ${AIE_FIXTURE_DIR} SOURCES fixtures/${f}.cpp)
  target_link_libraries(${f} PRIVATE ${OpenCV_LIBS})
endforeach()
foreach(f wrong_abi no_entry unresolved)
  add_library(fixture_${f} MODULE fixtures/${f}.c)
  target_include_directories(fixture_${f} PRIVATE ${PROJECT_SOURCE_DIR}/plugin-api/include)
  set_target_properties(fixture_${f} PROPERTIES PREFIX "" OUTPUT_NAME ${f}
    LIBRARY_OUTPUT_DIRECTORY ${AIE_FIXTURE_DIR}/broken)
endforeach()

aie_add_test(test_host
  SOURCES test_plugin_loading.cpp test_mission.cpp test_chain.cpp
  LIBS aie_host_core)
target_compile_definitions(test_host PRIVATE AIE_FIXTURE_DIR="${AIE_FIXTURE_DIR}")
add_dependencies(test_host test_invert test_classifier test_fusion fixture_wrong_abi fixture_no_entry fixture_unresolved)
