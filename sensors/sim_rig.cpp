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
                                          : normal_gravity_m_s2(settings.latitude_deg * kDegToRad)),
      imu_offset_r_m_(settings.C_b_r * settings.imu_offset_b_m),
      lever_arm_(!settings.table_offset_d_m.isZero(0.0) || !settings.imu_offset_b_m.isZero(0.0)) {}

RigState SimRig::at(double t) const {
  const VehicleState v = vehicle_.at(t);
  RigState s;
  s.table = table_(t);
  const Mat3 C_r_d_now = C_r_d(s.table.angles);
  const Mat3 C_b_d = C_r_d_now * settings_.C_b_r;
  s.C_d_n = v.C_d_n;
  s.C_b_n = v.C_d_n * C_b_d;
  const Mat3 C_n_b = s.C_b_n.transpose();
  // w_ib = w_in (Earth, seen in b) + w_nd (vehicle) + w_db (table).
  s.w_ib_b_rad_s = C_n_b * w_ie_n_rad_s_ + C_b_d.transpose() * v.w_nd_d_rad_s +
                   motor::table_body_rate_rad_s(s.table, settings_.C_b_r);
  s.a_imu_n_m_s2 = v.a_ref_n_m_s2;
  if (lever_arm_) {
    // rho: reference point to IMU in d, the table's offset fixed in d and the
    // IMU's turned by the table. Its second derivative seen from n, in d:
    // alpha x rho + w x (w x rho) + 2 w x rho' + rho'' with w = w_nd_d and
    // rho', rho'' the table's motion of the IMU relative to d.
    const Vec3& r_r = imu_offset_r_m_;
    const Vec3 w_dr_r = motor::table_rate_r_rad_s(s.table);
    const Vec3 rho_d = settings_.table_offset_d_m + C_r_d_now * r_r;
    const Vec3 drho_d = C_r_d_now * w_dr_r.cross(r_r);
    const Vec3 ddrho_d =
        C_r_d_now * (motor::table_accel_r_rad_s2(s.table).cross(r_r) + w_dr_r.cross(w_dr_r.cross(r_r)));
    const Vec3& w = v.w_nd_d_rad_s;
    s.a_imu_n_m_s2 +=
        v.C_d_n * (v.alpha_nd_d_rad_s2.cross(rho_d) + w.cross(w.cross(rho_d)) + 2.0 * w.cross(drho_d) + ddrho_d);
  }
  // The accelerometers sense the IMU point's acceleration minus gravity. The
  // Coriolis term of the Earth's rotation, 2 w_ie x v, is below 3e-4 m/s^2
  // (30 ug) at 2 m/s, far below an accelerometer bias of milli-g, and is left
  // out like the transport rate (docs/design.md sec. 2.4).
  s.f_b_m_s2 = C_n_b * (s.a_imu_n_m_s2 + Vec3(0.0, 0.0, g_m_s2_));
  return s;
}

IdealImu SimRig::ideal_imu(double t0, double t1) const {
  const double mid = 0.5 * (t0 + t1), half = 0.5 * (t1 - t0);
  const double x = std::sqrt(3.0 / 5.0);
  const RigState a = at(mid - x * half), b = at(mid), c = at(mid + x * half);
  return {(5.0 * a.w_ib_b_rad_s + 8.0 * b.w_ib_b_rad_s + 5.0 * c.w_ib_b_rad_s) / 18.0,
          (5.0 * a.f_b_m_s2 + 8.0 * b.f_b_m_s2 + 5.0 * c.f_b_m_s2) / 18.0};
}

IdealImu SimRig::ideal_imu(double t0, double t1, double kink) const {
  if (!(kink > t0 && kink < t1)) return ideal_imu(t0, t1);
  // Interval means: the whole one is the sides' weighted by their lengths.
  const IdealImu before = ideal_imu(t0, kink), after = ideal_imu(kink, t1);
  const double u = (kink - t0) / (t1 - t0);
  return {u * before.gyro_rad_s + (1.0 - u) * after.gyro_rad_s, u * before.accel_m_s2 + (1.0 - u) * after.accel_m_s2};
}

}  // namespace rotahrs::sensors
