#include "sim/levelling_run.hpp"

#include <cmath>

#include "sensors/sim_rig.hpp"

namespace rotahrs::sim {

SimLevelling simulate_levelling(const Scenario& sc, const Mat3& C_b_r_assumed, std::uint64_t seed, bool rotating,
                                int cycles) {
  sensors::VehicleMotionSettings still;
  still.initial = sc.motion.initial;
  const motor::Sequencer seq(sc.scheme);
  const sensors::SimRig rig(sc.rig, sensors::VehicleMotion(still),
                            rotating ? sensors::table_following(seq) : sensors::table_held_at_zero());
  sensors::TriadErrorModel accel(sc.accel, sensors::derive_seed(seed, 21));
  Leveller lv(C_b_r_assumed);
  const double dt = sc.dt_s();
  const long n = std::lround(cycles * sc.scheme.cycle_s() / dt);
  for (long k = 0; k < n; ++k) {
    const double t0 = static_cast<double>(k) * dt;
    lv.add(accel.apply(rig.ideal_imu(t0, t0 + dt).accel_m_s2, dt), rig.encoder_angles(t0 + dt, sc.encoder), dt);
  }
  SimLevelling out;
  out.estimate = lv.estimate();
  out.pitch_error_deg = out.estimate.pitch_rad * kRadToDeg - sc.motion.initial.pitch_deg;
  out.roll_error_deg = out.estimate.roll_rad * kRadToDeg - sc.motion.initial.roll_deg;
  out.expected = expected_level_accuracy(sc.accel.noise_density, sc.accel.bias.head<2>().cwiseAbs().maxCoeff(),
                                         out.estimate.averaged_s, rotating, 0.0, rig.gravity_m_s2());
  return out;
}

}  // namespace rotahrs::sim
