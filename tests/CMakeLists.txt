# The test suite. One executable per area; each is registered with CTest
# through gtest_discover_tests so that every TEST shows up on its own.
find_package(GTest REQUIRED)
include(GoogleTest)

# rotahrs_test(NAME SOURCES... LIBS lib...)
function(rotahrs_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE rotahrs_flags GTest::gtest GTest::gtest_main ${T_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}"
    ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
endfunction()

rotahrs_test(test_estimator SOURCES estimator/test_frames.cpp estimator/test_strapdown.cpp
  LIBS rotahrs_estimator LABELS unit)
rotahrs_test(test_motor SOURCES motor/test_scheme.cpp LIBS rotahrs_motor LABELS unit)
rotahrs_test(test_sensors SOURCES sensors/test_error_model.cpp sensors/test_sim_rig.cpp
  LIBS rotahrs_sensors LABELS unit)
rotahrs_test(test_sim SOURCES sim/test_scenario.cpp sim/test_paper_studies.cpp
  LIBS rotahrs_sim LABELS study)
