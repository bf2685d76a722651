aie_add_test(test_shipped_missions SOURCES test_shipped_missions.cpp LIBS aie_host_core)
add_dependencies(test_shipped_missions fusion clahe_sub dcp_uti)
if(TARGET aquavisnet)
  add_dependencies(test_shipped_missions aquavisnet)
endif()

# The CLI's view of the same: `aie config check` accepts every shipped mission
# and names the line of a broken one.
foreach(m default paper baseline clahe_only dcp_only)
  add_test(NAME missions.config_check.${m} COMMAND aie config check ${m})
  set_tests_properties(missions.config_check.${m} PROPERTIES LABELS unit)
endforeach()
add_test(NAME missions.config_check.reports_line
  COMMAND aie config check ${CMAKE_CURRENT_SOURCE_DIR}/broken_mission.pbtxt)
set_tests_properties(missions.config_check.reports_line PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "broken_mission.pbtxt:7:3: dcp_uti: parameter 'omega' = 1.7 is outside its range \\[0.5, 1\\]")
if(TARGET aquavisnet)
  add_test(NAME missions.config_check.fusion_plans_a_missing_enhancer
    COMMAND aie config check ${CMAKE_CURRENT_SOURCE_DIR}/fusion_missing_enhancer.pbtxt)
  set_tests_properties(missions.config_check.fusion_plans_a_missing_enhancer PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "fusion_missing_enhancer.pbtxt:6:1: fusion: 'fusion' can plan 'dcp_uti' \\(its parameter turbid_enhancer, by default\\), which is not one of the mission's enhancers \\(clahe_sub\\)")
endif()
