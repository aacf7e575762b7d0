rotahrs_test(test_estimator SOURCES test_frames.cpp test_strapdown.cpp LIBS rotahrs_estimator LABELS unit)
