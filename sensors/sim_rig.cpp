#include "sensors/sim_rig.hpp"

#include <cmath>

#include "motor/kinematics.hpp"

namespace rotahrs::sensors {

TableMotion table_held_at_zero() {
  return [](double) { return motor::GimbalState{}; };
}

TableMotion table_following(const motor::Sequencer& seq) {
  return [seq](double t) { return seq.at(t); };
}

SimRig::SimRig(const RigSettings& settings, VehicleMotion vehicle, TableMotion table)
    : settings_(settings),
      vehicle_(std::move(vehicle)),
      table_(std::move(table)),
      w_ie_n_rad_s_(earth_rate_n_rad_s(settings.latitude_deg * kDegToRad)),
      g_m_s2_(settings.gravity_m_s2 > 0.0 ? settings.gravity_m_s2
                                          : normal_gravity_m_s2(settings.latitude_deg * kDegToRad)) {}

RigState SimRig::at(double t) const {
  const VehicleState v = vehicle_.at(t);
  RigState s;
  s.table = table_(t);
  const Mat3 C_b_d = C_r_d(s.table.angles) * settings_.C_b_r;
  s.C_d_n = v.C_d_n;
  s.C_b_n = v.C_d_n * C_b_d;
  const Mat3 C_n_b = s.C_b_n.transpose();
  // w_ib = w_in (Earth, seen in b) + w_nd (vehicle) + w_db (table).
  s.w_ib_b_rad_s = C_n_b * w_ie_n_rad_s_ + C_b_d.transpose() * v.w_nd_d_rad_s +
                   motor::table_body_rate_rad_s(s.table, settings_.C_b_r);
  s.f_b_m_s2 = C_n_b * Vec3(0.0, 0.0, g_m_s2_);
  return s;
}

IdealImu SimRig::ideal_imu(double t0, double t1) const {
  const double mid = 0.5 * (t0 + t1), half = 0.5 * (t1 - t0);
  const double x = std::sqrt(3.0 / 5.0);
  const RigState a = at(mid - x * half), b = at(mid), c = at(mid + x * half);
  return {(5.0 * a.w_ib_b_rad_s + 8.0 * b.w_ib_b_rad_s + 5.0 * c.w_ib_b_rad_s) / 18.0,
          (5.0 * a.f_b_m_s2 + 8.0 * b.f_b_m_s2 + 5.0 * c.f_b_m_s2) / 18.0};
}

}  // namespace rotahrs::sensors
