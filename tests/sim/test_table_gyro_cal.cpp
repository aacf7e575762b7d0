// Online gyro calibration with the table as rate reference: it recovers the
// true scale factor and misalignment of the simulated gyro, and removing them
// shrinks the rotating AHRS's error (docs/design.md sec. 9).
#include <gtest/gtest.h>

#include "estimator/ahrs.hpp"
#include "estimator/table_gyro_cal.hpp"
#include "sensors/error_model.hpp"
#include "sensors/sim_rig.hpp"
#include "sim/study.hpp"

using namespace rotahrs;

TEST(TableGyroCal, RecoversTheTurnedColumnsOfDk) {
  sensors::TriadErrorSettings gyro;
  gyro.bias = Vec3(15, -10, 12) * kDegPerHourToRadPerSec;
  gyro.dK << 2e-3, -0.6 * kDegToRad, -0.6 * kDegToRad, -0.6 * kDegToRad, -1.5e-3, -0.6 * kDegToRad, -0.6 * kDegToRad,
      0.6 * kDegToRad, 1e-3;
  gyro.noise_density = 0.009 * kDegToRad;
  const motor::Sequencer seq(motor::RotaryScheme::paper16());
  const sensors::SimRig rig(sensors::RigSettings{}, sensors::VehicleMotion(sensors::VehicleMotionSettings{}),
                            sensors::table_following(seq));
  sensors::TriadErrorModel model(gyro, 5);
  TableGyroCalibrator cal(TableGyroCalSettings{}, Mat3::Identity(), earth_rate_n_rad_s(30.0 * kDegToRad));
  const double dt = 0.01;
  const int per_cycle = 12800;
  // Two cycles and 1 s: a step closes once the table has rested briefly,
  // here at the start of the third cycle.
  for (int k = 0; k < 2 * per_cycle + 100; ++k) {
    const double t1 = (k + 1) * dt;
    const sensors::RigState s = rig.at(t1);
    cal.add(model.apply(rig.ideal_imu(t1 - dt, t1).gyro_rad_s, dt), dt,
            {sensors::quantise_angle_rad(s.table.angles.outer_z_rad, 0.03),
             sensors::quantise_angle_rad(s.table.angles.inner_y_rad, 0.03)},
            s.C_b_n);
    if ((k + 1) % per_cycle == 0) cal.apply_at_cycle_end();
  }
  ASSERT_TRUE(cal.state().estimate_valid);
  EXPECT_EQ(cal.state().steps_used, 32u);
  EXPECT_EQ(cal.state().steps_rejected, 0u);
  // Columns y and z (the turned axes) to 2e-4 (0.01 deg); column x unobserved.
  // Measured: at most 1.1e-4 (dK[z][z]), so the bound is 1.75 times that.
  for (int i = 0; i < 3; ++i) {
    for (int j = 1; j < 3; ++j) EXPECT_NEAR(cal.dK()(i, j), gyro.dK(i, j), 2e-4) << i << "," << j;
    EXPECT_DOUBLE_EQ(cal.dK()(i, 0), 0.0);
  }
}

TEST(TableGyroCal, RemovingDkBeatsThePaperByAnOrderOfMagnitude) {
  using namespace rotahrs::sim;
  for (const char* name : {"paper-constant", "paper-constant-worst"}) {
    SCOPED_TRACE(name);
    const StudyResult r = run_study(load_scenario(name, default_scenario_dir(),
                                                  {"run.modes=[\"rotating\"]", "estimator.gyro_cal=[\"off\",\"on\"]"}));
    ASSERT_EQ(r.modes.size(), 2u);
    const ModeResult& off = r.modes[0].gyro_cal ? r.modes[1] : r.modes[0];
    const ModeResult& on = r.modes[0].gyro_cal ? r.modes[0] : r.modes[1];
    for (int a = 0; a < 3; ++a) {
      SCOPED_TRACE(kAngleNames[a]);
      // From the second cycle on, against the simulator's truth. Measured
      // 0.063 / 0.060 / 0.095 deg (paper-constant) and 0.068 / 0.057 / 0.077
      // (paper-constant-worst), deterministic: the bound 0.2 is about twice
      // that; without the calibration 1.2-4.7 deg, 13-69 times more.
      EXPECT_LE(on.summary[a].last_cycle_peak, 0.2);
      EXPECT_LE(on.summary[a].last_cycle_peak, off.summary[a].last_cycle_peak / 5.0);
    }
  }
}

TEST(TableGyroCal, AVehicleTurnDuringAStepIsNotUsed) {
  // Heading swing +-15 deg: the vehicle's own rotation would masquerade as
  // dK, so such steps are rejected.
  sensors::VehicleMotionSettings swing;
  swing.kind = sensors::VehicleMotionSettings::Kind::kSwing;
  const motor::Sequencer seq(motor::RotaryScheme::paper16());
  const sensors::SimRig rig(sensors::RigSettings{}, sensors::VehicleMotion(swing), sensors::table_following(seq));
  TableGyroCalibrator cal(TableGyroCalSettings{}, Mat3::Identity(), earth_rate_n_rad_s(30.0 * kDegToRad));
  const double dt = 0.01;
  for (int k = 0; k < 12800; ++k) {
    const double t1 = (k + 1) * dt;
    const sensors::RigState s = rig.at(t1);
    cal.add(rig.ideal_imu(t1 - dt, t1).gyro_rad_s, dt, s.table.angles, s.C_b_n);
  }
  EXPECT_GT(cal.state().steps_rejected, 8u);
}

TEST(TableGyroCal, AStepThatLostSamplesIsNotUsed) {
  // 50 ms of samples missing mid-turn (an IMU gap): that step's gyro
  // integral is short by about 2 deg, within the residual gate that a
  // plausible dK needs (0.02 rad + 3 % of the turn), so only the
  // interruption keeps it out of the fit.
  const motor::Sequencer seq(motor::RotaryScheme::paper16());
  const sensors::SimRig rig(sensors::RigSettings{}, sensors::VehicleMotion(sensors::VehicleMotionSettings{}),
                            sensors::table_following(seq));
  for (const bool told : {false, true}) {
    SCOPED_TRACE(told ? "interrupted" : "not told");
    TableGyroCalibrator cal(TableGyroCalSettings{}, Mat3::Identity(), earth_rate_n_rad_s(30.0 * kDegToRad));
    const double dt = 0.01;
    // One cycle and 1 s, so that the last step closes; samples in 3..3.05 s lost (step 1).
    for (int k = 0; k < 12900; ++k) {
      const double t1 = (k + 1) * dt;
      if (t1 > 3.0 + 1e-9 && t1 <= 3.05 + 1e-9) continue;
      const sensors::RigState s = rig.at(t1);
      if (told && std::abs(t1 - 3.06) < 1e-9) cal.interrupt();
      cal.add(rig.ideal_imu(t1 - dt, t1).gyro_rad_s, dt, s.table.angles, s.C_b_n);
    }
    EXPECT_EQ(cal.state().steps_used + cal.state().steps_rejected, 16u);
    EXPECT_EQ(cal.state().steps_rejected, told ? 1u : 0u);
  }
}
