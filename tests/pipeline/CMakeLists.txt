if(TARGET aie_pipeline)
  # The output files and stop signals alone (their header is the pipeline's own).
  aie_add_test(test_output_files SOURCES test_output_files.cpp LIBS aie_pipeline Boost::filesystem)
  target_include_directories(test_output_files PRIVATE ${PROJECT_SOURCE_DIR}/host/pipeline/src)

  # An enhancer that fails on every frame, for the run that must not end as a success.
  set(AIE_PIPELINE_FIXTURE_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixture-plugins)
  aie_add_plugin(always_fails OUTPUT_DIRECTORY ${AIE_PIPELINE_FIXTURE_DIR} SOURCES fixtures/always_fails.cpp)

  # How a run ends when it is stopped, fails or cannot write: the files it
  # leaves and the exit code, through run() and a real `aie run` process.
  aie_add_test(test_run_reliability_e2e SOURCES test_run_reliability_e2e.cpp
    LIBS aie_pipeline aie_sim aie_eval Boost::filesystem ${OpenCV_LIBS} LABELS e2e)
  target_include_directories(test_run_reliability_e2e PRIVATE ${PROJECT_SOURCE_DIR}/host/pipeline/src)
  target_compile_definitions(test_run_reliability_e2e PRIVATE
    AIE_PIPELINE_FIXTURE_DIR="${AIE_PIPELINE_FIXTURE_DIR}" AIE_EXE="$<TARGET_FILE:aie>")
  add_dependencies(test_run_reliability_e2e clahe_sub always_fails aie)
  set_tests_properties(${test_run_reliability_e2e_TESTS} PROPERTIES TIMEOUT 600)

  # Bad plugins on the search path and in an isolated chain (tests/host/fixtures/bad), through `aie`.
  aie_add_test(test_plugin_containment_e2e SOURCES test_plugin_containment_e2e.cpp
    LIBS aie_sim Boost::filesystem LABELS e2e)
  target_compile_definitions(test_plugin_containment_e2e PRIVATE
    AIE_BAD_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/host/fixture-plugins/bad" AIE_EXE="$<TARGET_FILE:aie>")
  add_dependencies(test_plugin_containment_e2e aie aie-plugin-host ${AIE_BAD_FIXTURES})
  set_tests_properties(${test_plugin_containment_e2e_TESTS} PROPERTIES TIMEOUT 300)

  # Map files through `aie run`: --save-map, then --load-map --localize in other water; refusals.
  aie_add_test(test_map_reuse_e2e SOURCES test_map_reuse_e2e.cpp
    LIBS aie_sim aie_eval Boost::filesystem LABELS e2e)
  target_compile_definitions(test_map_reuse_e2e PRIVATE AIE_EXE="$<TARGET_FILE:aie>")
  add_dependencies(test_map_reuse_e2e aie)
  set_tests_properties(${test_map_reuse_e2e_TESTS} PROPERTIES TIMEOUT 600)

  # A collapsing map flagged and left for a new one; clear water raises none (~3 min).
  aie_add_test(test_map_collapse_e2e SOURCES test_map_collapse_e2e.cpp
    LIBS aie_pipeline aie_sim Boost::filesystem LABELS e2e)
  set_tests_properties(${test_map_collapse_e2e_TESTS} PROPERTIES TIMEOUT 900)

  aie_add_test(test_run_e2e SOURCES test_run_e2e.cpp
    LIBS aie_pipeline aie_sim aie_eval aie_camera Boost::filesystem ${OpenCV_LIBS} LABELS e2e)
  add_dependencies(test_run_e2e fusion clahe_sub dcp_uti)
  if(TARGET aquavisnet)
    add_dependencies(test_run_e2e aquavisnet)
  endif()
  set_tests_properties(${test_run_e2e_TESTS} PROPERTIES TIMEOUT 600)
endif()

# The CLI fronts of the pipeline: a results table from a tiny experiment
# (the row must show an initialised, tracking run with its scale drift), and a clear error for a
# dataset that is not there.
if(TARGET aie_pipeline)
  add_test(NAME pipeline.experiment_table
    COMMAND aie experiment --conditions normal --missions baseline --frames 40 --seed 2 --quiet
            --out ${CMAKE_CURRENT_BINARY_DIR}/experiment_smoke)
  set_tests_properties(pipeline.experiment_table PROPERTIES LABELS e2e TIMEOUT 300
    # init, tracked (of them posed after init), keyframes, map points, ATE, ATE / distance, scale drift, fps
    PASS_REGULAR_EXPRESSION "\\| normal \\| baseline \\| [0-9.]+ \\| [0-9.]+% \\([0-9]+\\) \\| [0-9]+ \\| [0-9]+ \\| [0-9.]+ \\| [0-9.]+% \\| [0-9.]+ \\| [0-9.]+ \\|")
  add_test(NAME pipeline.run_missing_dataset
    COMMAND aie run --mission baseline --dataset ${CMAKE_CURRENT_BINARY_DIR}/no_such_sequence --out ${CMAKE_CURRENT_BINARY_DIR}/unused)
  set_tests_properties(pipeline.run_missing_dataset PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "aie run: .*no_such_sequence")
endif()
