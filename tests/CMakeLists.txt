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

# What keeps test runs apart (tests/support/isolation.hpp, header-only, used by every DDS test).
rotahrs_test(test_isolation SOURCES support/test_isolation.cpp LABELS unit)
# The mutation check (scripts/mutants.sh): its own scratch worktree and build
# under build/mutants of the source tree, some 35 minutes on two cores: long.
add_test(NAME mutants COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/mutants.sh)
set_tests_properties(mutants PROPERTIES LABELS long TIMEOUT 10800)

# One folder per area, mirroring the source tree.
add_subdirectory(estimator)
add_subdirectory(motor)
add_subdirectory(sensors)
add_subdirectory(storage)
add_subdirectory(sim)
add_subdirectory(ipc)
add_subdirectory(daemon)
add_subdirectory(hardware)
add_subdirectory(tools)
add_subdirectory(packaging)
