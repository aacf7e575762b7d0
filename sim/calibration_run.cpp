#include "sim/calibration_run.hpp"

#include <cmath>

#include "motor/moves.hpp"
#include "sensors/sim_rig.hpp"

namespace rotahrs::sim {

SimCalibration simulate_installation_calibration(const Scenario& sc, std::uint64_t seed) {
  const auto dirs = calibration_directions();
  const motor::CalibrationPlan cp =
      motor::make_calibration_plan({dirs.begin(), dirs.end()}, sc.calibration.settle_s, sc.calibration.dwell_s,
                                   sc.calibration.peak_rate_deg_s * kDegToRad);

  sensors::VehicleMotionSettings stand;  // level and still
  stand.initial.heading_deg = sc.motion.initial.heading_deg;
  const motor::MovePlan plan = cp.plan;
  const sensors::SimRig rig(sc.rig, sensors::VehicleMotion(stand), [plan](double t) { return plan.at(t); });
  sensors::TriadErrorModel gyro(sc.gyro, sensors::derive_seed(seed, 11));
  sensors::TriadErrorModel accel(sc.accel, sensors::derive_seed(seed, 12));

  std::array<DwellAverager, 4> avg;
  const double dt = sc.dt_s();
  const long n = std::lround(plan.duration_s() / dt);
  for (long k = 0; k < n; ++k) {
    const double t0 = static_cast<double>(k) * dt, t1 = t0 + dt;
    const sensors::IdealImu ideal = rig.ideal_imu(t0, t1);
    const Vec3 w = gyro.apply(ideal.gyro_rad_s, dt);
    const Vec3 f = accel.apply(ideal.accel_m_s2, dt);
    for (std::size_t i = 0; i < cp.windows.size(); ++i) {
      if (t0 >= cp.windows[i].start_s - 1e-9 && t1 <= cp.windows[i].end_s + 1e-9) {
        avg[i].add(f, w, rig.encoder_angles(t1, sc.encoder), dt);
      }
    }
  }
  SimCalibration out;
  out.duration_s = plan.duration_s();
  for (std::size_t i = 0; i < 4; ++i) out.dwells[i] = avg[i].finish(cp.windows[i].commanded);
  out.result = calibrate_installation(out.dwells, sc.calibration.settings);
  return out;
}

}  // namespace rotahrs::sim
