rotahrs_test(test_sim SOURCES test_scenario.cpp test_paper_studies.cpp test_calibration_run.cpp LIBS rotahrs_sim LABELS study)
