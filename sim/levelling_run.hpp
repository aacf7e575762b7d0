#pragma once
// Initial levelling on the simulated rig: the vehicle at the scenario's
// (static) attitude, the accelerometer with the scenario's errors, averaged
// over whole rotation cycles or over a static window with the table at zero.
#include <cstdint>

#include "estimator/alignment.hpp"
#include "sim/scenario.hpp"

namespace rotahrs::sim {

struct SimLevelling {
  LevelEstimate estimate;
  double pitch_error_deg = 0.0;  // estimate - truth
  double roll_error_deg = 0.0;
  LevelAccuracy expected;  // from the scenario's accelerometer noise and bias
};

// rotating: average over `cycles` whole cycles of the scheme; else a static
// window of the same length with the table at zero. The leveller assumes the
// installation C_b_r_assumed (whole cycles average a wrong one out too; a
// static window does not).
SimLevelling simulate_levelling(const Scenario& sc, const Mat3& C_b_r_assumed, std::uint64_t seed, bool rotating,
                                int cycles = 1);

}  // namespace rotahrs::sim
