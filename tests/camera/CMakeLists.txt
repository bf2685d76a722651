aie_add_test(test_camera SOURCES test_pinhole_camera.cpp LIBS aie_camera ${OpenCV_LIBS})
