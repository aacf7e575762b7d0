# Hardware backends and the record log, tested through their interfaces and
# file formats (docs/design.md sec. 13.4): fake sysfs trees, FIFOs, synthetic
# edge streams, fake step lines and clocks.
rotahrs_test(test_hw_iio SOURCES test_iio.cpp LIBS rotahrs_sensors_hw LABELS unit hardware)
rotahrs_test(test_hw_encoder SOURCES test_encoder.cpp LIBS rotahrs_sensors_hw LABELS unit hardware)
rotahrs_test(test_hw_stepper SOURCES test_stepper.cpp LIBS rotahrs_stepper LABELS unit hardware)
rotahrs_test(test_hw_record SOURCES test_record.cpp LIBS rotahrs_record rotahrs_sensors LABELS unit hardware)
target_compile_definitions(test_hw_record PRIVATE ROTAHRS_LOG_CORPUS="${PROJECT_SOURCE_DIR}/fuzz/corpus/log_reader")
# Each fuzz target's own checks, run over its seed corpus with any compiler.
function(fuzz_corpus_test name target corpus min_seeds)
  rotahrs_test(${name} SOURCES test_fuzz_corpus.cpp ${PROJECT_SOURCE_DIR}/fuzz/${target}.cpp ${ARGN})
  target_compile_definitions(${name} PRIVATE ROTAHRS_FUZZ_CORPUS="${PROJECT_SOURCE_DIR}/fuzz/corpus/${corpus}"
    ROTAHRS_FUZZ_MIN_SEEDS=${min_seeds})
endfunction()
fuzz_corpus_test(test_hw_fuzz_corpus fuzz_log_reader log_reader 9 LIBS rotahrs_record LABELS unit hardware)
fuzz_corpus_test(test_fuzz_corpus_config fuzz_config config 13 LIBS rotahrs_daemon_config LABELS unit)
fuzz_corpus_test(test_fuzz_corpus_calibration fuzz_calibration calibration 13 LIBS rotahrs_storage LABELS unit)
fuzz_corpus_test(test_fuzz_corpus_command fuzz_command command 8 LIBS rotahrs_daemon_outputs LABELS unit)
fuzz_corpus_test(test_fuzz_corpus_snapshot fuzz_snapshot snapshot 10 LIBS rotahrs_snapshot LABELS unit)
# Runs only where a gpio-sim chip exists; skipped with a message otherwise.
rotahrs_test(test_hw_gpiosim SOURCES test_gpiosim.cpp LIBS rotahrs_gpiod LABELS integration hardware)
# The libgpiod adapter without a chip: request flags, no-throw sets, the edge drain.
rotahrs_test(test_hw_gpiod_lines SOURCES test_gpiod_lines.cpp LIBS rotahrs_gpiod LABELS unit hardware)
