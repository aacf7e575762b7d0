// What the daemon's configuration means to the estimator and the motor: the
// one mapping, used by rotahrsd, by its recorder (the settings written to a
// log) and by `rotahrs replay --config`.
#include <algorithm>

#include "daemon/config.hpp"
#include "motor/moves.hpp"

namespace rotahrs::daemon {

motor::RotaryScheme rotary_scheme(const MotorSettings& m) {
  motor::RotaryScheme s = m.scheme;
  for (auto& st : s.steps) st.duration_s = m.step_duration_s;
  return s;
}

NavigatorSettings navigator_settings(const DaemonConfig& c) {
  NavigatorSettings n = c.estimator.nav;
  n.imu_rate_hz = c.imu.rate_hz;
  // One count of the encoders that give the table angle: the simulated
  // rig's quantisation, or a real encoder's 360 deg / counts per revolution.
  n.encoder_resolution_deg =
      c.motor.backend == MotorBackend::kSim ? c.motor.encoder_resolution_deg : 360.0 / c.motor.encoder.counts_per_rev;
  // How closely the table follows the plan the estimator is told: the
  // simulated one exactly; a replayed table's encoders are another run's.
  n.table_tracking_deg = c.motor.backend == MotorBackend::kSim      ? 0.0
                         : c.motor.backend == MotorBackend::kReplay ? -1.0
                                                                    : c.motor.tracking_deg;
  // The table's top acceleration: its scheme's steps, or a homing, parking
  // or calibration move (motor/moves.hpp), whichever is faster.
  n.table_accel_max_rad_s2 = std::max({rotary_scheme(c.motor).accel_max_rad_s2(),
                                       motor::move_accel_max_rad_s2(c.motor.home_rate_deg_s * kDegToRad),
                                       motor::move_accel_max_rad_s2(c.calibration.peak_rate_deg_s * kDegToRad)});
  n.gyro_range_rad_s = c.imu.gyro_range_deg_s * kDegToRad;
  n.accel_range_m_s2 = c.imu.accel_range_g * 9.80665;
  const bool cycle = c.estimator.level_mode == LevelMode::kCycle;
  n.level_window_s = cycle ? rotary_scheme(c.motor).cycle_s() : c.estimator.static_level_s;
  n.level_whole_cycles = cycle;
  switch (c.estimator.heading_source) {
    case HeadingSource::kSim:
      n.heading_deg = c.sim.heading_deg;
      n.heading_known = true;
      break;
    case HeadingSource::kConfig:
      n.heading_deg = c.estimator.heading_deg;
      n.heading_known = true;
      break;
    case HeadingSource::kNone:  // provisional until set-heading; flagged unknown, 1-sigma 180 deg
      n.heading_deg = c.estimator.heading_deg;
      n.heading_known = false;
      break;
    case HeadingSource::kGyrocompass:  // unknown until the gyrocompass (or a set-heading) gives it
      n.heading_deg = c.estimator.heading_deg;
      n.heading_known = false;
      n.heading_source = InitialHeading::kGyrocompass;
      break;
  }
  return n;
}

}  // namespace rotahrs::daemon
