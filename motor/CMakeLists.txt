# Rotary scheme, step profile, sequencer and table kinematics (pure); the
# stepper hardware drivers join here later.
add_library(rotahrs_motor
  scheme.cpp
  kinematics.cpp
  scheme_analysis.cpp
  moves.cpp)
target_link_libraries(rotahrs_motor PUBLIC rotahrs_estimator)
