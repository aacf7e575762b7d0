#pragma once
// The installation calibration procedure run on the simulated rig: the table
// visits the four directions (motor::make_calibration_plan), the simulated
// IMU (with the scenario's true installation error and sensor errors) is
// averaged over each dwell, and estimator::calibrate_installation solves it.
// The vehicle sits level and still on a stand, as a real calibration needs.
#include <array>
#include <cstdint>

#include "estimator/calibration.hpp"
#include "sim/scenario.hpp"

namespace rotahrs::sim {

struct SimCalibration {
  InstallCalibrationResult result;
  std::array<CalibrationDwell, 4> dwells;
  double duration_s = 0.0;  // length of the procedure, s
};

// Throws CalibrationError when the data is refused.
SimCalibration simulate_installation_calibration(const Scenario& sc, std::uint64_t seed);

}  // namespace rotahrs::sim
