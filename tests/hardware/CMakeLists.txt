# Hardware backends and the record log, tested through their interfaces and
# file formats (DESIGN-BRIEF.md sec. 9): fake sysfs trees, FIFOs, synthetic
# edge streams, fake step lines and clocks.
rotahrs_test(test_hw_iio SOURCES test_iio.cpp LIBS rotahrs_sensors_hw LABELS unit hardware)
rotahrs_test(test_hw_encoder SOURCES test_encoder.cpp LIBS rotahrs_sensors_hw LABELS unit hardware)
rotahrs_test(test_hw_stepper SOURCES test_stepper.cpp LIBS rotahrs_stepper LABELS unit hardware)
