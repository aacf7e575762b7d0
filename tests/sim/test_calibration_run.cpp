// The simulated installation calibration recovers the true installation, and
// compensating it shrinks the attitude oscillation (issue 3).
#include <gtest/gtest.h>

#include <cmath>

#include "sim/calibration_run.hpp"
#include "sim/levelling_run.hpp"
#include "sim/study.hpp"

using namespace rotahrs;
using namespace rotahrs::sim;

TEST(SimCalibration, RecoversOneDegreeInstallationNearItsNoiseLimit) {
  // 5 mg accelerometer bias, 100 ug/sqrt(Hz) noise, 0.03 deg encoders,
  // gyro with bias and noise: several true angles and seeds.
  // The limit is the accelerometer noise: each 10 s dwell's mean specific
  // force is known to N_a / sqrt(T) = 3.2e-5 g, 0.0018 deg of direction (the
  // commanded directions are whole multiples of the encoder step, so the
  // quantisation adds nothing at rest). Measured: at most 0.0021 deg over
  // the 12 cases (the three seeds give the same errors for every truth); the
  // bound is 5 times the dwell's noise, 0.009 deg (was 0.05 deg).
  const double dwell_noise_deg = 100e-6 / std::sqrt(10.0) * kRadToDeg;
  const std::vector<std::string> truths = {"[1, 1, 1]", "[-1, 1, -1]", "[1, -1, 0.5]", "[0.7, 1.2, -1.1]"};
  int n = 0;
  for (const auto& truth : truths) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const Scenario sc = parse_scenario(
          "[accel]\nbias_mg = [5, -5, 5]\nnoise_ug_rthz = 100\n[gyro]\nbias_deg_h = 15\nnoise_deg_s_rthz = 0.009\n"
          "[encoder]\nresolution_deg = 0.03\n[install]\ntrue_euler_deg = " +
              truth + "\n",
          "cal.toml");
      const SimCalibration c = simulate_installation_calibration(sc, seed);
      const Mat3 err = c.result.C_b_r * sc.rig.C_b_r.transpose();
      const Euler e = euler_from_dcm(err);
      SCOPED_TRACE(truth + " seed " + std::to_string(seed));
      EXPECT_LT(std::abs(e.pitch_rad) * kRadToDeg, 5.0 * dwell_noise_deg);
      EXPECT_LT(std::abs(e.roll_rad) * kRadToDeg, 5.0 * dwell_noise_deg);
      EXPECT_LT(std::abs(e.yaw_rad) * kRadToDeg, 5.0 * dwell_noise_deg);
      // The bias is the mean of four dwells: 100 ug / sqrt(40 s) = 0.016 mg
      // per axis; measured at most 0.027 mg (norm), bound 0.05 mg.
      EXPECT_LT((c.result.accel_bias_m_s2 - sc.accel.bias).norm(), 0.05 * 9.80665e-3);
      ++n;
    }
  }
  EXPECT_EQ(n, 12);
}

TEST(SimCalibration, CompensationShrinksTheOscillationToAThird) {
  const StudyResult r = run_study(load_scenario("paper-install", default_scenario_dir()));
  ASSERT_EQ(r.modes.size(), 2u);
  const ModeResult& raw = r.modes[0].compensation == Compensation::kAssumed ? r.modes[0] : r.modes[1];
  const ModeResult& cal = r.modes[0].compensation == Compensation::kCalibrated ? r.modes[0] : r.modes[1];
  for (int a = 0; a < 3; ++a) {
    SCOPED_TRACE(kAngleNames[a]);
    const double range_raw = raw.summary[a].max - raw.summary[a].min;
    const double range_cal = cal.summary[a].max - cal.summary[a].min;
    EXPECT_LE(range_cal, range_raw / 3.0);
  }
}

TEST(Levelling, CycleAveragingCancelsAccelerometerBias) {
  // Static vehicle, 5 mg bias on every axis: averaged over one rotation cycle
  // only the white noise is left, N_a / (g sqrt(T)) = 1e-4 / sqrt(128 s) rad
  // = 0.00051 deg 1-sigma (docs/design.md sec. 8.2); a static window keeps
  // atan(5e-3) = 0.29 deg.
  const double noise_1sigma_deg = 1e-4 / std::sqrt(128.0) * kRadToDeg;
  const Scenario sc = parse_scenario(
      "[accel]\nbias_mg = 5\nnoise_ug_rthz = 100\n[motion]\npitch_deg = 2\nroll_deg = -3\nheading_deg = 40\n",
      "lv.toml");
  const SimLevelling cycle = simulate_levelling(sc, Mat3::Identity(), 77, true);
  // Measured 0.00045 / 0.00030 deg (0.9 / 0.6 sigma); bound 4 sigma, 0.002
  // deg (was 0.05 deg, 100 sigma).
  EXPECT_LE(std::abs(cycle.pitch_error_deg), 4.0 * noise_1sigma_deg);
  EXPECT_LE(std::abs(cycle.roll_error_deg), 4.0 * noise_1sigma_deg);
  const SimLevelling still = simulate_levelling(sc, Mat3::Identity(), 77, false);
  // Measured 0.274 / 0.271 deg, 0.012 / 0.016 deg below atan(5e-3): the
  // vehicle's 2 / -3 deg tilt mixes in the z bias, sin(2-3 deg) x 0.29 deg.
  EXPECT_NEAR(std::abs(still.pitch_error_deg), 0.29, 0.04);
  EXPECT_NEAR(std::abs(still.roll_error_deg), 0.29, 0.04);
  // The reported expectation agrees with what happened.
  EXPECT_NEAR(still.expected.bias_deg, 0.286, 0.01);
  // (0.14 % above the closed form: the noise is in g0, the tilt divides by
  // the local gravity at 30 deg, 9.793 m/s^2.)
  EXPECT_NEAR(cycle.expected.total_deg, noise_1sigma_deg, 5e-3 * noise_1sigma_deg);
}
