# Fixture plugins live outside build/plugins so `aie plugins` never lists them.
set(AIE_FIXTURE_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixture-plugins)
foreach(f test_invert test_classifier test_fusion)
  aie_add_plugin(${f} OUTPUT_DIRECTORY ${AIE_FIXTURE_DIR} SOURCES fixtures/${f}.cpp)
  target_link_libraries(${f} PRIVATE ${OpenCV_LIBS})
endforeach()
aie_add_plugin(test_invert_stateless OUTPUT_DIRECTORY ${AIE_FIXTURE_DIR} SOURCES fixtures/test_invert.cpp)
target_link_libraries(test_invert_stateless PRIVATE ${OpenCV_LIBS})
target_compile_definitions(test_invert_stateless PRIVATE TEST_INVERT_STATELESS TEST_INVERT_NAME="test_invert_stateless")
foreach(f wrong_abi no_entry unresolved)
  add_library(fixture_${f} MODULE fixtures/${f}.c)
  target_include_directories(fixture_${f} PRIVATE ${PROJECT_SOURCE_DIR}/plugin-api/include)
  set_target_properties(fixture_${f} PROPERTIES PREFIX "" OUTPUT_NAME ${f}
    LIBRARY_OUTPUT_DIRECTORY ${AIE_FIXTURE_DIR}/broken)
endforeach()

# Hand-built tables (fixtures/abi_table.c), in abi/ so that only the tests
# that name them load them: fixture name, header directory, definitions.
set(AIE_ABI_FIXTURES)
function(aie_abi_fixture name include_dir)
  add_library(fixture_${name} MODULE fixtures/abi_table.c)
  target_include_directories(fixture_${name} PRIVATE ${include_dir})
  target_compile_definitions(fixture_${name} PRIVATE FIXTURE_NAME="${name}" ${ARGN})
  set_target_properties(fixture_${name} PROPERTIES PREFIX "" OUTPUT_NAME ${name}
    LIBRARY_OUTPUT_DIRECTORY ${AIE_FIXTURE_DIR}/abi)
  set(AIE_ABI_FIXTURES ${AIE_ABI_FIXTURES} fixture_${name} PARENT_SCOPE)
endfunction()
set(api ${PROJECT_SOURCE_DIR}/plugin-api/include)
# Built against the frozen copy of the first published header.
aie_abi_fixture(abi_1_0 ${PROJECT_SOURCE_DIR}/tests/plugin_api/abi_1_0)
aie_abi_fixture(abi_future_minor ${api} FIXTURE_FUTURE_MINOR)
aie_abi_fixture(abi_small_table ${api} "FIXTURE_STRUCT_SIZE=(AIE_PLUGIN_SIZE_1_0 - 8)")
aie_abi_fixture(abi_unknown_flag ${api} FIXTURE_FLAGS=0x80u)
aie_abi_fixture(abi_contradictory_flags ${api} "FIXTURE_FLAGS=(AIE_FLAG_STATELESS|AIE_FLAG_STATEFUL_IN_ORDER)")
aie_abi_fixture(abi_parallel_not_stateless ${api} FIXTURE_FLAGS=AIE_FLAG_PARALLEL_SAFE)
aie_abi_fixture(abi_resizes_output ${api} FIXTURE_BAD_OUTPUT=1)
aie_abi_fixture(abi_repoints_output ${api} FIXTURE_BAD_OUTPUT=2)
add_library(fixture_throws_raw MODULE fixtures/throws_raw.cpp)
target_include_directories(fixture_throws_raw PRIVATE ${api})
set_target_properties(fixture_throws_raw PROPERTIES PREFIX "" OUTPUT_NAME throws_raw
  LIBRARY_OUTPUT_DIRECTORY ${AIE_FIXTURE_DIR}/abi)

# Plugins that throw at load, crash, abort, exit or hang (fixtures/bad), in
# bad/ so that only the containment tests (and users trying them) search it.
set(AIE_BAD_FIXTURES)
foreach(mode init_throws segfault abort exit sleep)
  aie_add_plugin(bad_${mode} OUTPUT_DIRECTORY ${AIE_FIXTURE_DIR}/bad SOURCES fixtures/bad/bad_plugins.cpp)
  string(TOUPPER ${mode} upper)
  target_compile_definitions(bad_${mode} PRIVATE BAD_MODE_${upper}=1 BAD_NAME="bad_${mode}")
  # Uninstrumented even in a sanitizer build, so that each misbehaves as a
  # third-party plugin does (UBSan would end bad_segfault's null store with
  # exit(1) before it faults); they still link into the instrumented host.
  if(AIE_SANITIZE)
    target_compile_options(bad_${mode} PRIVATE -fno-sanitize=all)
  endif()
  list(APPEND AIE_BAD_FIXTURES bad_${mode})
endforeach()
set(AIE_BAD_FIXTURES ${AIE_BAD_FIXTURES} PARENT_SCOPE)

aie_add_test(test_host
  SOURCES test_plugin_loading.cpp test_mission.cpp test_chain.cpp test_abi.cpp test_plugin_scan.cpp
  LIBS aie_host_core)
target_compile_definitions(test_host PRIVATE AIE_FIXTURE_DIR="${AIE_FIXTURE_DIR}")
add_dependencies(test_host test_invert test_invert_stateless test_classifier test_fusion fixture_wrong_abi fixture_no_entry fixture_unresolved
  ${AIE_ABI_FIXTURES} fixture_throws_raw ${AIE_BAD_FIXTURES} aie-plugin-host)

# The chain in a child process (aie_isolation) against the bad plugins.
aie_add_test(test_isolation SOURCES test_isolated_chain.cpp LIBS aie_isolation aie_host_core)
target_compile_definitions(test_isolation PRIVATE AIE_FIXTURE_DIR="${AIE_FIXTURE_DIR}")
add_dependencies(test_isolation test_invert ${AIE_BAD_FIXTURES} aie-plugin-host)

# bench_isolation: the isolated chain's overhead per 640x480 frame (label bench; figures in docs/experiments).
add_executable(bench_isolation bench_isolation.cpp)
target_link_libraries(bench_isolation PRIVATE aie_isolation aie_host_core Boost::filesystem)
target_compile_definitions(bench_isolation PRIVATE AIE_FIXTURE_DIR="${AIE_FIXTURE_DIR}")
add_dependencies(bench_isolation test_invert aie-plugin-host)
add_test(NAME bench_isolation COMMAND bench_isolation 50)
set_tests_properties(bench_isolation PROPERTIES LABELS bench)
