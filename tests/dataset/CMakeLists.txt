aie_add_test(test_dataset SOURCES test_dataset.cpp LIBS aie_dataset Boost::filesystem ${OpenCV_LIBS})
