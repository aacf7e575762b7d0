# Rotary scheme, step profile, sequencer and table kinematics (pure); the
# stepper hardware drivers join here later.
add_library(rotahrs_motor
  scheme.cpp
  kinematics.cpp
  scheme_analysis.cpp
  moves.cpp)
target_link_libraries(rotahrs_motor PUBLIC rotahrs_core)

# Stepper step timing and the axis executor (pure: clock and lines are
# interfaces), plus a fake clock/line set for tests and dry runs.
add_library(rotahrs_stepper
  stepper_timing.cpp
  stepper_axis.cpp
  stepper_fake.cpp)
target_link_libraries(rotahrs_stepper PUBLIC rotahrs_motor rotahrs_flags)

# Every libgpiod use in one target, so the pure libraries never link it:
# stepper lines and quadrature encoder edges.
pkg_check_modules(GPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx)
add_library(rotahrs_gpiod gpiod_lines.cpp)
target_link_libraries(rotahrs_gpiod PUBLIC rotahrs_stepper rotahrs_sensors_hw PkgConfig::GPIODCXX)
