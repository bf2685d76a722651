aie_add_test(test_eval SOURCES test_eval.cpp LIBS aie_eval ${OpenCV_LIBS})
aie_add_test(test_same_place SOURCES test_same_place.cpp LIBS aie_eval)
