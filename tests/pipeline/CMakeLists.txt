if(TARGET aie_pipeline)
  aie_add_test(test_run_e2e SOURCES test_run_e2e.cpp
    LIBS aie_pipeline aie_sim aie_eval aie_camera Boost::filesystem ${OpenCV_LIBS} LABELS e2e)
  add_dependencies(test_run_e2e fusion clahe_sub dcp_uti)
  if(TARGET aquavisnet)
    add_dependencies(test_run_e2e aquavisnet)
  endif()
  set_tests_properties(${test_run_e2e_TESTS} PROPERTIES TIMEOUT 600)
endif()
