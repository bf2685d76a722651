aie_add_test(test_eval SOURCES test_eval.cpp LIBS aie_eval ${OpenCV_LIBS})
