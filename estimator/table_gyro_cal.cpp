#include "estimator/table_gyro_cal.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace rotahrs {

TableGyroCalibrator::TableGyroCalibrator(const TableGyroCalSettings& settings, const Mat3& C_b_r,
                                         const Vec3& w_ie_n_rad_s)
    : s_(settings), C_b_r_(C_b_r), w_ie_n_(w_ie_n_rad_s) {}

void TableGyroCalibrator::set_installation(const Mat3& C_b_r) { *this = TableGyroCalibrator(s_, C_b_r, w_ie_n_); }

void TableGyroCalibrator::add(const Vec3& raw_gyro_rad_s, double dt_s, const TableAngles& table, const Mat3& C_b_n) {
  if (!have_last_) {
    start_ = last_ = table;
    have_last_ = true;
    return;
  }
  const double rate =
      std::max(std::abs(table.outer_z_rad - last_.outer_z_rad), std::abs(table.inner_y_rad - last_.inner_y_rad)) / dt_s;
  last_ = table;
  integral_rad_ += (raw_gyro_rad_s - C_b_n.transpose() * w_ie_n_) * dt_s;
  integral_s_ += dt_s;
  const bool table_at_rest = rate < s_.rest_rate_rad_s;
  if (!table_at_rest) {
    moving_ = true;
    rest_s_ = 0.0;
    return;
  }
  rest_s_ += dt_s;
  if (moving_ && rest_s_ >= s_.rest_hold_s) {
    if (broken_)
      ++state_.steps_rejected;
    else
      close_step();
    moving_ = false;
  }
  if (!moving_) {
    // At rest between steps: the next step integrates from here.
    integral_rad_.setZero();
    integral_s_ = 0.0;
    start_ = table;
    broken_ = false;
  }
}

void TableGyroCalibrator::close_step() {
  const double dz = last_.outer_z_rad - start_.outer_z_rad, dy = last_.inner_y_rad - start_.inner_y_rad;
  const bool outer = std::abs(dz) >= std::abs(dy);
  const double turn = outer ? dz : dy, cross = outer ? dy : dz;
  const bool one_gimbal_turned = std::abs(cross) <= s_.max_cross_gimbal_rad;
  const bool long_enough = std::abs(turn) >= s_.min_step_rad;
  if (!one_gimbal_turned || !long_enough) {
    ++state_.steps_rejected;
    return;
  }
  // The axis is fixed in b during a one-gimbal turn; the outer axis seen from
  // the platform depends on the inner angle, which did not change.
  const Vec3 axis_r = outer ? Vec3(Ry(start_.inner_y_rad).transpose() * Vec3::UnitZ()) : Vec3::UnitY();
  const Vec3 theta_b = turn * (C_b_r_.transpose() * axis_r);
  const Vec3 y = integral_rad_ - theta_b;
  // A vehicle turn during the step shows as a residual far beyond any
  // plausible dK plus bias: such a step is not a reference.
  const bool vehicle_quiet = y.norm() <= s_.max_residual_rad + s_.max_residual_fraction * std::abs(turn);
  if (!vehicle_quiet) {
    ++state_.steps_rejected;
    return;
  }
  Eigen::Vector4d phi;
  phi << theta_b, integral_s_;
  phi_phi_ += phi * phi.transpose();
  y_phi_ += y * phi.transpose();
  ++steps_in_fit_;
  ++state_.steps_used;
}

void TableGyroCalibrator::apply_at_cycle_end() {
  if (steps_in_fit_ < static_cast<std::uint64_t>(s_.min_steps)) return;
  // Pseudo-inverse: directions never turned about stay unobserved (zero).
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(phi_phi_, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector4d sv = svd.singularValues();
  Eigen::Vector4d inv = Eigen::Vector4d::Zero();
  for (int i = 0; i < 4; ++i)
    if (sv[i] > 1e-9 * sv[0]) inv[i] = 1.0 / sv[i];
  const Eigen::Matrix4d pinv = svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
  const Eigen::Matrix<double, 3, 4> X = y_phi_ * pinv;
  dK_ = X.leftCols<3>();
  correction_ = (Mat3::Identity() + dK_).inverse();
  state_.estimate_valid = true;
  ++state_.cycles;
  // Older cycles count less, so slow changes (temperature) are followed.
  phi_phi_ *= s_.forget_per_cycle;
  y_phi_ *= s_.forget_per_cycle;
  steps_in_fit_ = 0;
}

}  // namespace rotahrs
