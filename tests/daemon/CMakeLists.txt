# The navigator (pure) and the daemon: faults, lifecycle, signals, config, unit file.
rotahrs_test(test_navigator SOURCES test_navigator.cpp LIBS rotahrs_estimator rotahrs_sensors LABELS unit)
