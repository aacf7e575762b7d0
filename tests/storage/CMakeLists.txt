rotahrs_test(test_storage SOURCES test_calibration_file.cpp LIBS rotahrs_storage LABELS unit)
