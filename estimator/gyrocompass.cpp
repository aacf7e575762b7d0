#include "estimator/gyrocompass.hpp"

#include <cmath>
#include <limits>

#include <boost/math/distributions/students_t.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "estimator/ahrs.hpp"

namespace rotahrs {
namespace {

// Rotation vector of a rotation matrix, accurate for tiny angles (the
// per-sample Earth rotation is ~1e-6 rad).
Vec3 rotation_vector(const Mat3& C) {
  Quat q(C);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double n = q.vec().norm();
  if (n < 1e-300) return Vec3::Zero();
  return q.vec() * (2.0 * std::atan2(n, q.w()) / n);
}

// Right Jacobian of SO(3): exp(phi + delta) = exp(phi) exp(J_r(phi) delta) to first order.
Mat3 right_jacobian(const Vec3& phi) {
  const double a2 = phi.squaredNorm();
  const Mat3 K = skew(phi);
  if (a2 < 1e-8) return Mat3::Identity() - 0.5 * K + K * K / 6.0;
  const double a = std::sqrt(a2);
  return Mat3::Identity() - (1.0 - std::cos(a)) / a2 * K + (a - std::sin(a)) / (a2 * a) * K * K;
}

}  // namespace

double student_t_coverage_factor(double dof) {
  if (!(dof >= 1.0)) return std::numeric_limits<double>::infinity();
  // Two-sided, the normal's mass beyond 3 sigma: 2.6998e-3.
  constexpr double kNormalTail3Sigma = 2.6997960632601866e-3;
  const boost::math::students_t t(dof);
  return boost::math::quantile(boost::math::complement(t, 0.5 * kNormalTail3Sigma)) / 3.0;
}

void Gyrocompass::reset() {
  all_ = whole_ = Sums{};
  cyc_dt_s_ = closed_dt_s_ = closed_yy_ = 0.0;
  cyc_y_.setZero();
  closed_y_.setZero();
  closed_Ay_.setZero();
  cyc_A_.setZero();
  closed_A_.setZero();
  closed_AA_.setZero();
  cycles_ = 0;
  coverage_factor_ = 1.0;
  chain_open_ = broken_ = false;
  chain_dt_s_ = last_end_error_rad_ = 0.0;
}

void Gyrocompass::interrupt() {
  chain_open_ = false;
  broken_ = true;
}

void Gyrocompass::add(const Vec3& gyro_rad_s, const TableAngles& start, const TableAngles& end, double dt_s,
                      bool end_exact, double start_error_rad, double end_error_rad) {
  if (!(dt_s > 0.0)) return;
  const Mat3 C_b_d_end = C_r_d(end) * C_b_r_;
  if (!chain_open_) {
    if (broken_ && all_.samples > 0) all_.break_error_rad += last_end_error_rad_ + start_error_rad;
    broken_ = false;
    chain_open_ = true;
    chain_C_b_d_start_ = C_r_d(start) * C_b_r_;
    chain_rotation_b_.setIdentity();
    chain_sum_C_dt_.setZero();
    chain_dt_s_ = 0.0;
  }
  // The bias regressor: a bias delta in b changes y dt by C_b_d(end) J_r delta
  // (y is small), which is the bias turned into d and averaged over the
  // interval: exact for a turn about one axis at a constant rate. Inside a
  // chain the inexact angle turns only the bias, second order.
  chain_rotation_b_ = chain_rotation_b_ * quat_from_rotation_vector(gyro_rad_s * dt_s).toRotationMatrix();
  chain_sum_C_dt_.noalias() += C_b_d_end * right_jacobian(gyro_rad_s * dt_s) * dt_s;
  chain_dt_s_ += dt_s;
  if (!end_exact) return;
  chain_open_ = false;
  last_end_error_rad_ = end_error_rad;
  commit(chain_C_b_d_start_, chain_rotation_b_, C_b_d_end, chain_sum_C_dt_, chain_dt_s_);
}

void Gyrocompass::commit(const Mat3& C_b_d_start, const Mat3& rotation_b, const Mat3& C_b_d_end, const Mat3& sum_C_dt,
                         double dt_s) {
  const Vec3 y = rotation_vector(C_b_d_start * rotation_b * C_b_d_end.transpose()) / dt_s;
  const Mat3 C = sum_C_dt / dt_s;
  all_.dt_s += dt_s;
  all_.C_dt.noalias() += C * dt_s;
  all_.y_dt.noalias() += y * dt_s;
  all_.Cty_dt.noalias() += C.transpose() * y * dt_s;
  all_.yy_dt += y.squaredNorm() * dt_s;
  ++all_.samples;
  if (!(cycle_s_ > 0.0)) return;
  cyc_dt_s_ += dt_s;
  cyc_y_.noalias() += y * dt_s;
  cyc_A_.noalias() += C * dt_s;
  if (cyc_dt_s_ < cycle_s_ - 0.5 * dt_s) return;
  // A whole cycle: home again.
  ++cycles_;
  if (cycles_ >= 2) coverage_factor_ = student_t_coverage_factor(3.0 * static_cast<double>(cycles_) - 3.0);
  closed_dt_s_ += cyc_dt_s_;
  closed_y_ += cyc_y_;
  closed_A_ += cyc_A_;
  closed_yy_ += cyc_y_.squaredNorm() / cyc_dt_s_;
  closed_Ay_.noalias() += cyc_A_.transpose() * cyc_y_ / cyc_dt_s_;
  closed_AA_.noalias() += cyc_A_.transpose() * cyc_A_ / cyc_dt_s_;
  cyc_dt_s_ = 0.0;
  cyc_y_.setZero();
  cyc_A_.setZero();
  whole_ = all_;
}

GyrocompassEstimate Gyrocompass::estimate(const Vec3& mean_f_d, double level_sigma_rad) const {
  GyrocompassEstimate e;
  const Sums& n = cycles_ >= 1 ? whole_ : all_;
  e.averaged_s = n.dt_s;
  if (n.samples < 4 || !(n.dt_s > 0.0)) return e;
  Eigen::Matrix<double, 6, 6> AtA;
  AtA << Mat3::Identity() * n.dt_s, n.C_dt, n.C_dt.transpose(), Mat3::Identity() * n.dt_s;
  Eigen::Matrix<double, 6, 1> Aty;
  Aty << n.y_dt, n.Cty_dt;
  // The Earth rate and the bias separate only if the table turned the bias
  // around: with the table held the bias regressor is constant and the
  // Schur complement of the bias block (T I over whole cycles) collapses to
  // rounding. Then there is no fit, not a garbage one marked valid.
  const Mat3 schur = AtA.topLeftCorner<3, 3>() - AtA.topRightCorner<3, 3>() * AtA.bottomRightCorner<3, 3>().inverse() *
                                                     AtA.bottomLeftCorner<3, 3>();
  const double smallest = Eigen::SelfAdjointEigenSolver<Mat3>(0.5 * (schur + schur.transpose())).eigenvalues()(0);
  if (!(smallest >= 0.1 * AtA(0, 0))) return e;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(AtA);
  if (ldlt.info() != Eigen::Success) return e;
  const Eigen::Matrix<double, 6, 1> theta = ldlt.solve(Aty);
  if (!theta.allFinite()) return e;
  // sum dt |y - A theta|^2 = sum dt |y|^2 - theta^T A^T W y at the optimum;
  // each sample contributes 3 N^2 in expectation (e has variance N^2 / dt per axis).
  const Vec3 w = theta.head<3>(), b = theta.tail<3>();
  double noise2 = std::max(0.0, n.yy_dt - theta.dot(Aty)) / (3.0 * static_cast<double>(n.samples) - 6.0);
  if (cycles_ >= 2) {
    // sum_k T_k |w_k - w|^2 = sum |S_y - S_A b|^2 / T - 2 w . (sum S_y - sum S_A b) + |w|^2 sum T,
    // each cycle contributing 3 N^2 in expectation, less the 3 of w (b is shared by all samples).
    const double uu = closed_yy_ - 2.0 * b.dot(closed_Ay_) + b.dot(closed_AA_ * b);
    const double scatter = uu - 2.0 * w.dot(closed_y_ - closed_A_ * b) + w.squaredNorm() * closed_dt_s_;
    const double dof = 3.0 * static_cast<double>(cycles_) - 3.0;
    noise2 = std::max(0.0, scatter) / dof;
    e.cycles = cycles_;
    e.noise_rad_s_rthz = std::sqrt(noise2);
    // An error scaled by an estimated sigma is Student-t with dof degrees of
    // freedom, whose tails are heavier than the normal's: with the variance
    // factor dof / (dof - 2) alone 1.6 % of the estimates from 2 cycles lay
    // beyond 3 sigma (0.27 % for a normal). The reported sigma carries the
    // factor that puts as much of t inside 3 sigma as of a normal: 3.07 with
    // 2 cycles, 1.63 with 3, 1.16 with 7 (docs/estimator.md sec. 8.2).
    noise2 *= coverage_factor_ * coverage_factor_;
  }
  const Eigen::Matrix<double, 6, 6> P = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity()) * noise2;
  e.w_ie_d_rad_s = w;
  e.gyro_bias_b_rad_s = b;
  if (e.cycles == 0) e.noise_rad_s_rthz = std::sqrt(noise2);

  // Into the levelled vehicle frame L (yaw 0): w_L = Rz(-yaw) w_ie_n, whose
  // horizontal part is h (sin yaw, cos yaw).
  const Euler tilt = level_from_accel(mean_f_d);
  const Mat3 C_d_L = dcm_from_euler({tilt.pitch_rad, tilt.roll_rad, 0.0});
  const Vec3 w_L = C_d_L * e.w_ie_d_rad_s;
  const Mat3 P_L = C_d_L * P.topLeftCorner<3, 3>() * C_d_L.transpose();
  const double h2 = w_L.x() * w_L.x() + w_L.y() * w_L.y();
  if (!(h2 > 0.0)) return e;
  const double yaw = std::atan2(w_L.x(), w_L.y());
  const Eigen::RowVector2d J(w_L.y() / h2, -w_L.x() / h2);  // d yaw / d (x, y)
  const double var_fit = J * P_L.topLeftCorner<2, 2>() * J.transpose();
  // A tilt error turns the vertical Earth rate into the horizontal.
  const double tilt_term = level_sigma_rad * std::abs(w_L.z()) / std::sqrt(h2);
  // Angle errors left at breaks add straight to the summed rotation: at
  // their bounds (on both gimbals), as a rate over the time averaged, across north.
  const double break_term = std::sqrt(2.0) * n.break_error_rad / (n.dt_s * std::sqrt(h2));
  e.heading_deg = heading_deg_from_yaw(yaw);
  e.sigma_deg = std::sqrt(std::max(0.0, var_fit) + tilt_term * tilt_term + break_term * break_term) * kRadToDeg;
  // At rest the vehicle turns with the Earth alone: the fit must find its
  // rate, Omega sin(latitude) up and Omega cos(latitude) across. A steady
  // turn of the vehicle adds to it, and no scatter shows it: a yaw of
  // 0.01 deg/s is 40 times the horizontal Earth rate at 30 deg, and with
  // a heading wrong by degrees the fit's 1-sigma would be the ARW's. The
  // tilt's error moves Earth rate between the two parts.
  const double up_rad_s = kEarthRate_rad_s * std::sin(latitude_rad_);
  const double across_rad_s = kEarthRate_rad_s * std::cos(latitude_rad_);
  const Eigen::RowVector2d u_h = Eigen::RowVector2d(w_L.x(), w_L.y()) / std::sqrt(h2);
  const double var_up = P_L(2, 2) + std::pow(level_sigma_rad * across_rad_s, 2);
  const double var_across = u_h * P_L.topLeftCorner<2, 2>() * u_h.transpose() + std::pow(level_sigma_rad * up_rad_s, 2);
  const double gate = kGyrocompassTurnGateSigma, scale_rad_s = kGyrocompassScaleAllowance * kEarthRate_rad_s;
  e.vehicle_turned = std::abs(w_L.z() - up_rad_s) > gate * std::sqrt(var_up) + scale_rad_s ||
                     std::abs(std::sqrt(h2) - across_rad_s) > gate * std::sqrt(var_across) + scale_rad_s;
  // A 1-sigma beyond half a turn says nothing: no heading.
  e.valid = std::isfinite(e.heading_deg) && std::isfinite(e.sigma_deg) && e.sigma_deg <= 180.0 && !e.vehicle_turned;
  return e;
}

double gyrocompass_limit_deg(double noise, double latitude_deg, double averaged_s) {
  return noise / (kEarthRate_rad_s * std::cos(latitude_deg * kDegToRad) * std::sqrt(averaged_s)) * kRadToDeg;
}

const char* gyrocompass_refusal(double latitude_deg, double budget_s, double target_sigma_deg) {
  if (!std::isfinite(latitude_deg) || std::abs(latitude_deg) > kGyrocompassMaxLatitudeDeg)
    return "gyrocompassing needs |latitude| <= 80 deg: nearer the pole the Earth rate's horizontal part (north) is "
           "too small against the gyro noise";
  if (!std::isfinite(budget_s) || !(budget_s > 0.0))
    return "gyrocompassing needs a time budget > 0 s: the heading comes from averaging the Earth rate over it";
  if (!std::isfinite(target_sigma_deg) || target_sigma_deg < 0.0)
    return "gyrocompassing target 1-sigma must be >= 0 deg (0: use the whole budget)";
  return nullptr;
}

}  // namespace rotahrs
