# The navigator (pure) and the daemon: faults, lifecycle, signals, config, unit file.
rotahrs_test(test_navigator SOURCES test_navigator.cpp LIBS rotahrs_estimator rotahrs_sensors LABELS unit)
# Issue 12's fault matrix on the estimator pipeline with the daemon's settings and rig; the
# daemon's 8 s steps are labelled long (ctest -L long), CI runs 2 s steps.
rotahrs_test(test_fault_matrix SOURCES test_fault_matrix.cpp LIBS rotahrs_daemon LABELS unit)
rotahrs_test(test_fault_matrix_long SOURCES test_fault_matrix.cpp LIBS rotahrs_daemon LABELS long)
target_compile_definitions(test_fault_matrix_long PRIVATE ROTAHRS_FAULT_MATRIX_LONG=1)
rotahrs_test(test_daemon_faults SOURCES test_daemon_faults.cpp LIBS rotahrs_daemon rotahrs_record LABELS integration)
# The pure-Python example reader runs in test_rotahrsd (scripts/deps.sh installs python3).
find_program(ROTAHRS_PYTHON3 python3 REQUIRED)
rotahrs_test(test_rotahrsd SOURCES test_rotahrsd.cpp LIBS rotahrs_daemon rotahrs_record LABELS integration)
target_compile_definitions(test_rotahrsd PRIVATE ROTAHRSD_PATH="$<TARGET_FILE:rotahrsd>" SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ROTAHRS_CLI="$<TARGET_FILE:rotahrs>" EXAMPLE_C_READER="$<TARGET_FILE:snapshot_reader_example>"
  PYTHON3="${ROTAHRS_PYTHON3}")
add_dependencies(test_rotahrsd rotahrsd rotahrs snapshot_reader_example)
rotahrs_test(test_record_replay SOURCES test_record_replay.cpp LIBS rotahrs_daemon rotahrs_record LABELS integration)
# motor.backend = "gpiod" on fake lines and clock; the gpio-sim case skips without a chip.
rotahrs_test(test_gpiod_backend SOURCES test_gpiod_backend.cpp LIBS rotahrs_daemon LABELS unit hardware)
# imu.backend = "iio" through make_backends on a fake sysfs tree and FIFO.
rotahrs_test(test_iio_backend SOURCES test_iio_backend.cpp LIBS rotahrs_daemon LABELS unit hardware)
rotahrs_test(test_sim_backends SOURCES test_sim_backends.cpp LIBS rotahrs_daemon LABELS unit)
rotahrs_test(test_daemon_outputs SOURCES test_daemon_outputs.cpp LIBS rotahrs_dds rotahrs_snapshot rotahrs_storage nlohmann_json::nlohmann_json LABELS integration)
target_compile_definitions(test_daemon_outputs PRIVATE ROTAHRSD_PATH="$<TARGET_FILE:rotahrsd>" ROTAHRS_CLI="$<TARGET_FILE:rotahrs>")
add_dependencies(test_daemon_outputs rotahrsd rotahrs)
# How the daemon's state maps onto the snapshot and DDS words (pure).
rotahrs_test(test_output_mapping SOURCES test_output_mapping.cpp LIBS rotahrs_daemon_outputs LABELS unit)
# NMEA 0183: the formatter byte for byte (pure), the UDP and serial transports on loopback and a pty pair.
rotahrs_test(test_nmea SOURCES test_nmea.cpp LIBS rotahrs_daemon_outputs LABELS unit)
# The motor thread's logic on a perfect table, tick by tick (pure).
rotahrs_test(test_motor_control SOURCES test_motor_control.cpp LIBS rotahrs_daemon LABELS unit)
# The motor loop's lock onto the IMU's clock, around a reference clock of known rate (pure).
rotahrs_test(test_phase_lock SOURCES test_phase_lock.cpp LIBS rotahrs_daemon LABELS unit)
rotahrs_test(test_seqlock SOURCES test_seqlock.cpp LIBS rotahrs_daemon LABELS unit)
# Online gyro calibration in the daemon, and its replay; the 10-minute run of
# the paper's scheme is labelled long (ctest -L long).
rotahrs_test(test_daemon_gyro_cal SOURCES test_daemon_gyro_cal.cpp LIBS rotahrs_daemon rotahrs_record LABELS integration)
rotahrs_test(test_daemon_gyro_cal_long SOURCES test_daemon_gyro_cal.cpp LIBS rotahrs_daemon rotahrs_record LABELS long)
target_compile_definitions(test_daemon_gyro_cal_long PRIVATE ROTAHRS_GYRO_CAL_LONG=1)
# The configuration library alone (no daemon threads): modes, sim-only keys, heading source, gyro_cal, motor.scheme.
rotahrs_test(test_daemon_config SOURCES test_daemon_config.cpp LIBS rotahrs_daemon_config LABELS unit)
# Input from outside at start and run time (issue 12): the state file's path, ring memory, network text in the log.
rotahrs_test(test_daemon_start SOURCES test_daemon_start.cpp LIBS rotahrs_daemon_outputs LABELS unit)
# A flood of commands denies no one else (issue 12, defect 6): the rate limiter, the queue, the DDS sink on loopback.
rotahrs_test(test_command_flood SOURCES test_command_flood.cpp LIBS rotahrs_daemon_outputs LABELS integration)
# DDS Security on loopback (issue 18): roles, unauthenticated and foreign
# participants, tampered documents, expired certificates. On a claimed wire domain.
rotahrs_test(test_dds_security SOURCES test_dds_security.cpp LIBS rotahrs_daemon_outputs rotahrs_dds_loopback LABELS integration)
