#include "estimator/attitude_ekf.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace rotahrs {
namespace {

constexpr int kN = AttitudeEkf::kStates;
using MatN3 = Eigen::Matrix<double, kN, 3>;

// First index of each block of the error state.
constexpr int kPhi = 0, kGyroBias = 3, kAccelBias = 6, kScale = 9, kClone = 18, kCreep = 21, kSpeed = 24;
// A state out of use (the clone and the creep between rests) keeps this
// variance and no correlation, so P stays positive definite, rad^2, (rad/s)^2.
constexpr double kUnusedVariance = 1.0;

void isolate(AttitudeEkf::MatN& P, int first, double variance) {
  P.block<3, kN>(first, 0).setZero();
  P.block<kN, 3>(0, first).setZero();
  P.diagonal().segment<3>(first).setConstant(variance);
}

}  // namespace

AttitudeEkf::AttitudeEkf(const EkfSettings& settings, const EkfSensorSpec& spec)
    : settings_(settings), spec_(spec), w_ie_n_rad_s_(earth_rate_n_rad_s(spec.latitude_deg * kDegToRad)) {}

void AttitudeEkf::reset_covariance() {
  gyro_bias_rad_s_.setZero();
  accel_bias_m_s2_.setZero();
  K_.setZero();
  I_plus_K_inv_.setIdentity();
  speed_m_s_ = 0.0;
  P_.setZero();
  P_(kSpeed, kSpeed) = settings_.turn_speed_m_s * settings_.turn_speed_m_s;
  P_.diagonal().segment<3>(kGyroBias).setConstant(spec_.gyro_bias_rad_s * spec_.gyro_bias_rad_s);
  P_.diagonal().segment<3>(kAccelBias).setConstant(spec_.accel_bias_m_s2 * spec_.accel_bias_m_s2);
  set_scale_misalignment_prior(settings_.scale_factor_sigma, settings_.misalignment_sigma_rad);
  dynamics_var_ = 0.0;
  drop_clone();
}

void AttitudeEkf::start(double tilt_sigma_rad, double heading_sigma_rad) {
  if (!started_) {
    reset_covariance();
    started_ = true;
  }
  P_.block<3, kN>(kPhi, 0).setZero();
  P_.block<kN, 3>(0, kPhi).setZero();
  P_(0, 0) = P_(1, 1) = tilt_sigma_rad * tilt_sigma_rad;
  P_(2, 2) = heading_sigma_rad * heading_sigma_rad;
  drop_clone();
  clear_window();
}

void AttitudeEkf::seed_accel_bias(const Vec3& bias_m_s2, double sigma_m_s2) {
  const double variance = sigma_m_s2 * sigma_m_s2;
  if (!(variance < P_.diagonal().segment<3>(kAccelBias).minCoeff())) return;
  accel_bias_m_s2_ = bias_m_s2;
  isolate(P_, kAccelBias, variance);
}

void AttitudeEkf::clone_attitude(const Mat3& C_d_n) {
  if (!clone_valid_) {
    creep_rad_s_.setZero();
    const double sigma = settings_.rate_ref_creep_sigma_deg_s * kDegToRad;
    isolate(P_, kCreep, sigma * sigma);
  }
  // phi_c = phi: the clone's rows and columns are phi's, its variance
  // phi's, and so is its covariance with phi.
  P_.block<3, kN>(kClone, 0) = P_.block<3, kN>(kPhi, 0);
  P_.block<kN, 3>(0, kClone) = P_.block<kN, 3>(0, kPhi);
  P_.block<3, 3>(kClone, kClone) = P_.block<3, 3>(kPhi, kPhi);
  clone_C_d_n_ = C_d_n;
  clone_age_s_ = 0.0;
  clone_valid_ = true;
}

void AttitudeEkf::drop_clone() {
  isolate(P_, kClone, kUnusedVariance);
  isolate(P_, kCreep, kUnusedVariance);
  creep_rad_s_.setZero();
  clone_valid_ = false;
}

void AttitudeEkf::restart_scale_misalignment(bool calibrated) {
  // The clone's link to the old K's error goes with it.
  drop_clone();
  K_.setZero();
  I_plus_K_inv_.setIdentity();
  P_.block<9, kN>(kScale, 0).setZero();
  P_.block<kN, 9>(0, kScale).setZero();
  if (calibrated) {
    set_scale_misalignment_prior(settings_.scale_misalignment_sigma_calibrated,
                                 settings_.scale_misalignment_sigma_calibrated);
  } else {
    set_scale_misalignment_prior(settings_.scale_factor_sigma, settings_.misalignment_sigma_rad);
  }
}

void AttitudeEkf::set_scale_misalignment_prior(double scale_sigma, double misalignment_sigma_rad) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double sigma = i == j ? scale_sigma : misalignment_sigma_rad;
      P_(kScale + 3 * i + j, kScale + 3 * i + j) = sigma * sigma;
    }
}

void AttitudeEkf::inflate_attitude(double sigma_rad) {
  P_.diagonal().segment<3>(kPhi).array() += sigma_rad * sigma_rad;
}

void AttitudeEkf::set_heading_sigma(double sigma_rad) {
  // A new heading from outside: its error is independent of everything the
  // filter knew.
  P_.row(2).setZero();
  P_.col(2).setZero();
  P_(2, 2) = sigma_rad * sigma_rad;
  drop_clone();
}

void AttitudeEkf::clear_window() {
  window_s_ = 0.0;
  sum_C_n_b_dt_.setZero();
  sum_C_b_n_dt_.setZero();
  sum_C_b_n_W_dt_.setZero();
  sum_residual_dt_.setZero();
  sum_norm_dt_ = 0.0;
}

void AttitudeEkf::accumulate(const Mat3& C_b_n, const Vec3& gyro_rad_s, const Vec3& accel_m_s2, double dt_s) {
  const Vec3 f_b = accel_m_s2 - accel_bias_m_s2_;
  // C_n_b (0, 0, g) is the specific force at rest: g times C_b_n's third
  // row. The accelerometer gives the mean over the interval, so the
  // prediction is turned back half the interval's rotation theta: the table
  // turning at 45 deg/s moves it 0.11 deg in 5 ms, which the tilt would take.
  const Vec3 f_end_b = spec_.gravity_m_s2 * C_b_n.row(2).transpose();
  const Vec3 f_rest_b = f_end_b + (0.5 * dt_s * gyro_rad_s).cross(f_end_b);
  sum_C_n_b_dt_.noalias() += C_b_n.transpose() * dt_s;
  sum_C_b_n_dt_.noalias() += C_b_n * dt_s;
  // C_b_n dK w = sum_ij C_b_n.col(i) w_j dK_ij: column 3i + j of C_b_n W(w).
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) sum_C_b_n_W_dt_.col(3 * i + j).noalias() += C_b_n.col(i) * (gyro_rad_s[j] * dt_s);
  sum_residual_dt_.noalias() += (f_b - f_rest_b) * dt_s;
  sum_norm_dt_ += f_b.norm() * dt_s;
  window_s_ += dt_s;
}

EkfVerdict AttitudeEkf::update(const Vec3& turn_x_forward_n_rad_s, bool table_rotating, const Mat3* rate_ref_C_d_n,
                               Vec3& phi_n_rad) {
  phi_n_rad.setZero();
  EkfVerdict verdict;
  const double T = window_s_;
  if (!(T > 0.0)) return verdict;

  // Propagation over the window (docs/estimator.md sec. 3):
  //   phi' = -w_ie x phi - C_b_n (d_bg + dK w), biases random walks, K and
  //   the clone constant, the speed Gauss-Markov.
  MatN Phi = MatN::Identity();
  const double speed_decay = std::exp(-T / settings_.turn_speed_tau_s);
  Phi(kSpeed, kSpeed) = speed_decay;
  speed_m_s_ *= speed_decay;
  Phi.block<3, 3>(kPhi, kPhi) -= skew(w_ie_n_rad_s_) * T;
  Phi.block<3, 3>(kPhi, kGyroBias) = -sum_C_b_n_dt_;
  Phi.block<3, 9>(kPhi, kScale) = -sum_C_b_n_W_dt_;
  const double q_phi = spec_.gyro_noise_rad_s_rthz * spec_.gyro_noise_rad_s_rthz * T;
  const double q_bg =
      2.0 * settings_.gyro_bias_drift_rad_s * settings_.gyro_bias_drift_rad_s / settings_.gyro_bias_tau_s * T;
  const double q_ba = settings_.accel_bias_walk_m_s2_rts * settings_.accel_bias_walk_m_s2_rts * T;
  P_ = Phi * P_ * Phi.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  P_.diagonal().segment<3>(kPhi).array() += q_phi;
  P_.diagonal().segment<3>(kGyroBias).array() += q_bg;
  P_.diagonal().segment<3>(kAccelBias).array() += q_ba;
  P_(kSpeed, kSpeed) += settings_.turn_speed_m_s * settings_.turn_speed_m_s * (1.0 - speed_decay * speed_decay);
  if (clone_valid_) {
    clone_age_s_ += T;
    const double walk = settings_.rate_ref_creep_walk_deg_s_rts * kDegToRad;
    P_.diagonal().segment<3>(kCreep).array() += walk * walk * T;
  }

  // The measurements one after the other, each on top of the corrections
  // of those before it.
  VecN dx = VecN::Zero();
  finite_ = true;
  verdict.gravity = gravity_update(turn_x_forward_n_rad_s, table_rotating, T, dx);
  if (finite_ && rate_ref_C_d_n != nullptr && clone_valid_) verdict.rate_ref = rate_ref_update(*rate_ref_C_d_n, dx);
  if (!finite_ || !dx.allFinite()) {
    reset_covariance();
    ++resets_;
    return {GravityVerdict::kFilterReset, RateRefVerdict::kNone};
  }
  phi_n_rad = dx.segment<3>(kPhi);
  gyro_bias_rad_s_ += dx.segment<3>(kGyroBias);
  accel_bias_m_s2_ += dx.segment<3>(kAccelBias);
  speed_m_s_ += dx[kSpeed];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) K_(i, j) += dx[kScale + 3 * i + j];
  I_plus_K_inv_ = (Mat3::Identity() + K_).inverse();
  if (clone_valid_) {
    creep_rad_s_ += dx.segment<3>(kCreep);
    const Vec3 phi_c = dx.segment<3>(kClone);
    const double angle = phi_c.norm();
    if (angle > 0.0) clone_C_d_n_ = Eigen::AngleAxisd(angle, phi_c / angle).toRotationMatrix() * clone_C_d_n_;
  }
  return verdict;
}

GravityVerdict AttitudeEkf::gravity_update(const Vec3& turn_x_forward_n_rad_s, bool table_rotating, double T,
                                           VecN& dx) {
  // Gravity (docs/estimator.md sec. 4): z = mean(f - b_a - C_n_b (g + (w x fwd) v))
  //   = mean(C_n_b) [g x] phi + d_ba + mean(C_n_b) (w x fwd) d_v + noise.
  const Mat3 mean_C_n_b = sum_C_n_b_dt_ / T;
  const Vec3 centripetal_b = mean_C_n_b * turn_x_forward_n_rad_s;  // per m/s
  const Vec3 z = sum_residual_dt_ / T - centripetal_b * speed_m_s_;
  const double norm_excess_m_s2 = std::abs(sum_norm_dt_ / T - spec_.gravity_m_s2);
  Mat3N H = Mat3N::Zero();
  H.block<3, 3>(0, kPhi) = mean_C_n_b * skew(Vec3(0.0, 0.0, spec_.gravity_m_s2));
  H.block<3, 3>(0, kAccelBias).setIdentity();
  H.col(kSpeed) = centripetal_b;
  clear_window();
  if (norm_excess_m_s2 > settings_.norm_gate_m_s2) return GravityVerdict::kRejectedNorm;

  const double dyn_m_s2 = settings_.norm_noise_gain * norm_excess_m_s2;
  const double r0 = spec_.accel_noise_m_s2_rthz * spec_.accel_noise_m_s2_rthz / T +
                    settings_.accel_floor_m_s2 * settings_.accel_floor_m_s2 + dyn_m_s2 * dyn_m_s2;
  // Detected dynamics (docs/estimator.md sec. 4.3): what the innovation
  // shows beyond the covariance's expectation, per axis, rises at once and
  // decays; the gate judges the innovation against the earlier level.
  const Mat3 HPHt = H * P_ * H.transpose();
  const double expected = HPHt.trace() / 3.0 + r0;
  // All of |z|^2, not a third: an acceleration lies along one axis, and R is isotropic.
  const double excess = std::max(0.0, z.squaredNorm() - expected);
  dynamics_var_ *= std::exp(-T / settings_.dynamics_tau_s);
  const double d2 = chi2(HPHt, r0 + dynamics_var_, z);
  dynamics_var_ = std::max(dynamics_var_, excess);
  if (!std::isfinite(d2)) {
    finite_ = false;
    return GravityVerdict::kFilterReset;
  }
  if (d2 > settings_.chi2_gate) return GravityVerdict::kRejectedChi2;
  // The update's R includes this window's dynamics.
  joseph_update(H, z, r0 + dynamics_var_, table_rotating, dx);
  return finite_ ? GravityVerdict::kUsed : GravityVerdict::kFilterReset;
}

RateRefVerdict AttitudeEkf::rate_ref_update(const Mat3& C_d_n, VecN& dx) {
  // The vehicle rested at the clone and rests now, the table turned in
  // between (docs/estimator.md sec. 4.6): the attitude change the gyro
  // integrated is the creep and its error, z = w_c T - (phi - phi_c) + v.
  // R: one encoder count at each end and gimbal.
  const Eigen::AngleAxisd turned(C_d_n * clone_C_d_n_.transpose());
  const Vec3 z = turned.angle() * turned.axis() - creep_rad_s_ * clone_age_s_;
  Mat3N H = Mat3N::Zero();
  H.block<3, 3>(0, kPhi) = -Mat3::Identity();
  H.block<3, 3>(0, kClone) = Mat3::Identity();
  H.block<3, 3>(0, kCreep) = clone_age_s_ * Mat3::Identity();
  const double r = spec_.encoder_resolution_rad * spec_.encoder_resolution_rad / 3.0 + 1e-12;
  const Vec3 innovation = z - H * dx;
  const double d2 = chi2(H * P_ * H.transpose(), r, innovation);
  if (!std::isfinite(d2)) {
    finite_ = false;
    return RateRefVerdict::kNone;
  }
  if (d2 > settings_.chi2_gate) {
    // The vehicle turned more than a creep: the next rest starts over.
    drop_clone();
    return RateRefVerdict::kRejectedChi2;
  }
  joseph_update(H, z, r, true, dx);
  return RateRefVerdict::kUsed;
}

double AttitudeEkf::chi2(const Mat3& HPHt, double r, const Vec3& innovation) {
  Mat3 S = HPHt;
  S.diagonal().array() += r;
  const Eigen::LLT<Mat3> S_llt(S);
  return S_llt.info() == Eigen::Success ? innovation.dot(S_llt.solve(innovation)) : std::nan("");
}

void AttitudeEkf::joseph_update(const Mat3N& H, const Vec3& z, double r, bool learn_K, VecN& dx) {
  // K = P H^T S^-1; the Joseph form keeps P symmetric positive definite
  // under rounding, and is right for any gain, so a consider state's zero
  // rows keep P honest.
  const MatN3 PHt = P_ * H.transpose();
  Mat3 S = H * PHt;
  S.diagonal().array() += r;
  MatN3 K = S.llt().solve(PHt.transpose()).transpose();
  if (!learn_K) K.block<9, 3>(kScale, 0).setZero();
  MatN IKH = MatN::Identity();
  IKH.noalias() -= K * H;
  MatN P_new = IKH * P_ * IKH.transpose();
  P_new.noalias() += r * K * K.transpose();
  P_new = 0.5 * (P_new + P_new.transpose()).eval();  // eval: the transpose aliases P_new
  if (!P_new.allFinite()) {
    finite_ = false;
    return;
  }
  P_ = P_new;
  dx += K * (z - H * dx);
}

Vec3 AttitudeEkf::euler_sigma_rad(const Mat3& C_d_n) const {
  // A small rotation phi (n) of C = Rz(yaw) Rx(pitch) Ry(roll) changes the
  // angles by M^-1 phi, M = [z, Rz x, Rz Rx y] (docs/estimator.md sec. 5).
  const Euler e = euler_from_dcm(C_d_n);
  const Mat3 Rz_yaw = Rz(e.yaw_rad);
  Mat3 M;
  M.col(0) = Vec3::UnitZ();
  M.col(1) = Rz_yaw * Vec3::UnitX();
  M.col(2) = Rz_yaw * Rx(e.pitch_rad) * Vec3::UnitY();
  const Mat3 M_inv = M.inverse();
  const Mat3 P_euler = M_inv * P_.block<3, 3>(kPhi, kPhi) * M_inv.transpose();
  // (yaw, pitch, roll) -> (pitch, roll, heading); heading = -yaw, same sigma.
  return {std::sqrt(P_euler(1, 1)), std::sqrt(P_euler(2, 2)), std::sqrt(P_euler(0, 0))};
}

}  // namespace rotahrs
