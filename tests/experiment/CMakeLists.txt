if(TARGET aie_experiment)
  aie_add_test(test_experiment SOURCES test_experiment.cpp LIBS aie_experiment Boost::filesystem)
  # One short simulated condition through the whole experiment.
  aie_add_test(test_experiment_e2e SOURCES test_experiment_e2e.cpp LIBS aie_experiment Boost::filesystem
    LABELS e2e)
  # Every condition with the shipped missions: no loop or merge false by the truth.
  aie_add_test(test_false_places_e2e SOURCES test_false_places_e2e.cpp LIBS aie_experiment Boost::filesystem
    LABELS e2e)
endif()
