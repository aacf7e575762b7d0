# The navigator (pure) and the daemon: faults, lifecycle, signals, config, unit file.
rotahrs_test(test_navigator SOURCES test_navigator.cpp LIBS rotahrs_estimator rotahrs_sensors LABELS unit)
rotahrs_test(test_daemon_faults SOURCES test_daemon_faults.cpp LIBS rotahrs_daemon LABELS integration)
