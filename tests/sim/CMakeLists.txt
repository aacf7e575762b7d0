rotahrs_test(test_sim SOURCES test_scenario.cpp test_paper_studies.cpp test_calibration_run.cpp test_table_gyro_cal.cpp LIBS rotahrs_sim LABELS study)
