#include "estimator/alignment.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "estimator/ahrs.hpp"

namespace rotahrs {

void Leveller::reset() {
  sum_f_d_dt_.setZero();
  sum_f_b_dt_.setZero();
  sum_C_d_b_dt_.setZero();
  averaged_s_ = 0.0;
}

void Leveller::add(const Vec3& accel_m_s2, const TableAngles& table, double dt_s) {
  const Mat3 C_b_d = C_r_d(table) * C_b_r_;
  sum_f_d_dt_.noalias() += C_b_d * accel_m_s2 * dt_s;
  sum_f_b_dt_ += accel_m_s2 * dt_s;
  sum_C_d_b_dt_ += C_b_d.transpose() * dt_s;
  averaged_s_ += dt_s;
}

LevelEstimate Leveller::estimate() const {
  LevelEstimate e = level_vehicle(averaged_s_ > 0.0 ? Vec3(sum_f_d_dt_ / averaged_s_) : Vec3(0, 0, 1));
  e.averaged_s = averaged_s_;
  return e;
}

LevelBias Leveller::accel_bias() const {
  LevelBias b;
  if (averaged_s_ <= 0.0) return b;
  // The bias from the means (alignment.hpp); solved only where separable.
  const Mat3 M = sum_C_d_b_dt_ / averaged_s_;
  const Mat3 A = Mat3::Identity() - M * M.transpose();
  b.bias_separation = std::max(0.0, Eigen::SelfAdjointEigenSolver<Mat3>(A, Eigen::EigenvaluesOnly).eigenvalues()(0));
  if (b.bias_separation > 1e-6)
    b.accel_bias_b_m_s2 = A.ldlt().solve(sum_f_b_dt_ / averaged_s_ - M * (sum_f_d_dt_ / averaged_s_));
  return b;
}

LevelEstimate level_vehicle(const Vec3& mean_f_d) {
  const Euler lv = level_from_accel(mean_f_d);
  LevelEstimate e;
  e.pitch_rad = lv.pitch_rad;
  e.roll_rad = lv.roll_rad;
  e.mean_f_d_m_s2 = mean_f_d;
  return e;
}

Mat3 C_d_n_from_level(const LevelEstimate& level, double heading_deg) {
  return dcm_from_euler({level.pitch_rad, level.roll_rad, yaw_rad_from_heading(heading_deg)});
}

LevelAccuracy expected_level_accuracy(double noise, double bias, double averaged_s, bool whole_cycles, double missing_s,
                                      double g) {
  LevelAccuracy a;
  a.noise_deg = averaged_s > 0.0 ? noise / (g * std::sqrt(averaged_s)) * kRadToDeg : 0.0;
  const double left_m_s2 = averaged_s > 0.0 ? std::min(bias, 2.0 * missing_s * bias / averaged_s) : bias;
  a.bias_deg = std::atan2(whole_cycles ? left_m_s2 : bias, g) * kRadToDeg;
  a.total_deg = std::hypot(a.noise_deg, a.bias_deg);
  return a;
}

}  // namespace rotahrs
