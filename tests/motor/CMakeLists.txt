rotahrs_test(test_motor SOURCES test_scheme.cpp LIBS rotahrs_motor LABELS unit)
