rotahrs_test(test_estimator SOURCES test_frames.cpp test_strapdown.cpp test_calibration.cpp LIBS rotahrs_estimator LABELS unit)
