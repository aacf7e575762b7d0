#include "estimator/ahrs.hpp"

#include "estimator/alignment.hpp"

#include <cmath>

namespace rotahrs {

Euler level_from_accel(const Vec3& f) {
  Euler e;
  e.pitch_rad = std::atan2(f.y(), std::hypot(f.x(), f.z()));
  e.roll_rad = std::atan2(-f.x(), f.z());
  e.yaw_rad = 0.0;
  return e;
}

Ahrs::Ahrs(const AhrsSettings& settings) : settings_(settings), strapdown_(settings.strapdown) {}

Mat3 Ahrs::imu_attitude_for(const Mat3& C_d_n, const TableAngles& table) const {
  // Inverse of C_d_n = C_b_n C_b_r^T C_r_d^T.
  return C_d_n * rotahrs::C_r_d(table) * settings_.C_b_r;
}

void Ahrs::set_vehicle_attitude(const Mat3& C_d_n, const TableAngles& table) {
  strapdown_.reset(Quat(imu_attitude_for(C_d_n, table)));
}

void Ahrs::align(const Vec3& mean_accel_b, double vehicle_heading_deg, const TableAngles& table) {
  // Gravity seen in the vehicle frame gives the vehicle's tilt directly.
  const Vec3 f_d = rotahrs::C_r_d(table) * settings_.C_b_r * mean_accel_b;
  set_vehicle_attitude(C_d_n_from_level(level_vehicle(f_d), vehicle_heading_deg), table);
}

Mat3 vehicle_dcm(const Mat3& C_b_n, const Mat3& C_b_r, const TableAngles& table) {
  return C_b_n * C_b_r.transpose() * C_r_d(table).transpose();
}

Mat3 Ahrs::C_d_n(const TableAngles& table) const { return vehicle_dcm(strapdown_.C_b_n(), settings_.C_b_r, table); }

}  // namespace rotahrs
