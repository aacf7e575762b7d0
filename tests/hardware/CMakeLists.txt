# Hardware backends and the record log, tested through their interfaces and
# file formats (docs/design.md sec. 13.4): fake sysfs trees, FIFOs, synthetic
# edge streams, fake step lines and clocks.
rotahrs_test(test_hw_iio SOURCES test_iio.cpp LIBS rotahrs_sensors_hw LABELS unit hardware)
rotahrs_test(test_hw_encoder SOURCES test_encoder.cpp LIBS rotahrs_sensors_hw LABELS unit hardware)
rotahrs_test(test_hw_stepper SOURCES test_stepper.cpp LIBS rotahrs_stepper LABELS unit hardware)
rotahrs_test(test_hw_record SOURCES test_record.cpp LIBS rotahrs_record rotahrs_sensors LABELS unit hardware)
target_compile_definitions(test_hw_record PRIVATE ROTAHRS_LOG_CORPUS="${PROJECT_SOURCE_DIR}/fuzz/corpus/log_reader")
# The fuzz target's own checks, run over its corpus with any compiler.
rotahrs_test(test_hw_fuzz_corpus SOURCES test_fuzz_corpus.cpp ${PROJECT_SOURCE_DIR}/fuzz/fuzz_log_reader.cpp
  LIBS rotahrs_record LABELS unit hardware)
target_compile_definitions(test_hw_fuzz_corpus PRIVATE ROTAHRS_LOG_CORPUS="${PROJECT_SOURCE_DIR}/fuzz/corpus/log_reader")
# Runs only where a gpio-sim chip exists; skipped with a message otherwise.
rotahrs_test(test_hw_gpiosim SOURCES test_gpiosim.cpp LIBS rotahrs_gpiod LABELS integration hardware)
