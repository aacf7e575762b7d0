#include "estimator/calibration.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace rotahrs {

std::array<TableAngles, 4> calibration_directions() {
  return {TableAngles{0.0, 0.0}, TableAngles{0.0, kPi / 2}, TableAngles{0.0, kPi}, TableAngles{0.0, -kPi / 2}};
}

void DwellAverager::add(const Vec3& f, const Vec3& w, const TableAngles& table, double dt) {
  sum_f_ += f * dt;
  sum_w_ += w * dt;
  sum_f2_ += f.squaredNorm() * dt;
  sum_z_ += table.outer_z_rad * dt;
  sum_y_ += table.inner_y_rad * dt;
  t_s_ += dt;
}

CalibrationDwell DwellAverager::finish(const TableAngles& commanded) const {
  CalibrationDwell d;
  d.commanded = commanded;
  d.averaged_s = t_s_;
  if (t_s_ <= 0.0) return d;
  d.table = {sum_z_ / t_s_, sum_y_ / t_s_};
  d.mean_accel_m_s2 = sum_f_ / t_s_;
  d.mean_gyro_rad_s = sum_w_ / t_s_;
  // E|f - mean|^2 = E|f|^2 - |mean|^2 (clamped: rounding can dip below 0).
  d.accel_std_m_s2 = std::sqrt(std::max(0.0, sum_f2_ / t_s_ - d.mean_accel_m_s2.squaredNorm()));
  return d;
}

namespace {

std::string fmt(double v, int prec = 4) {
  std::ostringstream o;
  o.precision(prec);
  o << v;
  return o.str();
}

void check_dwell(const CalibrationDwell& d, int i, const InstallCalibrationSettings& s) {
  const std::string where =
      "direction " + std::to_string(i + 1) + " (inner " + fmt(d.commanded.inner_y_rad * kRadToDeg) + " deg): ";
  const bool dwell_long_enough = d.averaged_s >= s.min_dwell_s;
  if (!dwell_long_enough)
    throw CalibrationError(where + "dwell " + fmt(d.averaged_s) + " s is shorter than " + fmt(s.min_dwell_s) + " s");
  const double table_err_deg = std::max(std::abs(d.table.outer_z_rad - d.commanded.outer_z_rad),
                                        std::abs(d.table.inner_y_rad - d.commanded.inner_y_rad)) *
                               kRadToDeg;
  const bool table_settled = table_err_deg <= s.max_table_error_deg;
  if (!table_settled)
    throw CalibrationError(where + "table not settled: encoder " + fmt(table_err_deg) + " deg from the command");
  const bool table_still = d.mean_gyro_rad_s.norm() * kRadToDeg <= s.max_mean_rate_deg_s;
  if (!table_still)
    throw CalibrationError(where + "turning at " + fmt(d.mean_gyro_rad_s.norm() * kRadToDeg) +
                           " deg/s (table not settled or vehicle moving)");
  const bool vehicle_at_rest = d.accel_std_m_s2 <= s.max_accel_std_m_s2;
  if (!vehicle_at_rest)
    throw CalibrationError(where + "vehicle moving: specific force varies by " + fmt(d.accel_std_m_s2) + " m/s^2 RMS");
  if (!d.mean_accel_m_s2.allFinite() || !d.mean_gyro_rad_s.allFinite())
    throw CalibrationError(where + "non-finite data");
}

}  // namespace

InstallCalibrationResult calibrate_installation(const std::array<CalibrationDwell, 4>& dwells,
                                                const InstallCalibrationSettings& s) {
  const auto dirs = calibration_directions();
  for (int i = 0; i < 4; ++i) {
    const double off = std::abs(wrap_deg_180((dwells[i].commanded.inner_y_rad - dirs[i].inner_y_rad) * kRadToDeg)) +
                       std::abs(wrap_deg_180((dwells[i].commanded.outer_z_rad - dirs[i].outer_z_rad) * kRadToDeg));
    if (off > 1e-6)
      throw CalibrationError("direction " + std::to_string(i + 1) + " was not commanded to inner " +
                             fmt(dirs[i].inner_y_rad * kRadToDeg) + " deg, outer 0 deg");
    check_dwell(dwells[i], i, s);
  }

  InstallCalibrationResult r;
  // Gravity flips between opposite directions, the bias does not.
  const Vec3 bias_a = 0.5 * (dwells[0].mean_accel_m_s2 + dwells[2].mean_accel_m_s2);
  const Vec3 bias_b = 0.5 * (dwells[1].mean_accel_m_s2 + dwells[3].mean_accel_m_s2);
  r.bias_disagreement_m_s2 = (bias_a - bias_b).norm();
  if (r.bias_disagreement_m_s2 > s.max_bias_disagreement_m_s2)
    throw CalibrationError("inconsistent: the opposite pairs give accelerometer biases " +
                           fmt(r.bias_disagreement_m_s2) + " m/s^2 apart (vehicle not level or moved between dwells?)");
  r.accel_bias_m_s2 = 0.5 * (bias_a + bias_b);

  std::array<Vec3, 4> f_b, f_r;
  double mag_min = 1e300, mag_max = 0.0, mag_sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    f_b[i] = dwells[i].mean_accel_m_s2 - r.accel_bias_m_s2;
    const double m = f_b[i].norm();
    mag_min = std::min(mag_min, m);
    mag_max = std::max(mag_max, m);
    mag_sum += m;
    // The norm is frame-independent, so |f_b| is the r-frame magnitude; the
    // direction comes from the encoders: f_r = C_d_r f_d.
    f_r[i] = m * (C_r_d(dwells[i].table).transpose() * s.f_d_unit.normalized());
  }
  r.magnitude_spread = (mag_max - mag_min) / (mag_sum / 4.0);
  if (!(mag_sum > 0.0) || r.magnitude_spread > s.max_magnitude_spread)
    throw CalibrationError("inconsistent: bias-free specific force magnitudes differ by " +
                           fmt(r.magnitude_spread * 100.0) + " % (limit " + fmt(s.max_magnitude_spread * 100.0) +
                           " %)");

  // Wahba: maximise tr(C_r_b^T B) with B = sum f_b f_r^T.
  Mat3 B = Mat3::Zero();
  for (int i = 0; i < 4; ++i) B += f_b[i] * f_r[i].transpose();
  const Eigen::JacobiSVD<Mat3> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 sv = svd.singularValues();
  r.singular_ratio = sv[0] > 0.0 ? sv[1] / sv[0] : 0.0;
  if (r.singular_ratio < s.rank_ratio_min)
    throw CalibrationError("degenerate: the directions span less than a plane (singular value ratio " +
                           fmt(r.singular_ratio) + ")");
  const Mat3 U = svd.matrixU(), V = svd.matrixV();
  const Vec3 M(1.0, 1.0, U.determinant() * V.determinant());
  const Mat3 C_r_b = U * M.asDiagonal() * V.transpose();
  r.C_b_r = C_r_b.transpose();
  r.euler = euler_from_dcm(r.C_b_r);

  double worst = 0.0;
  for (int i = 0; i < 4; ++i) {
    const Vec3 predicted = C_r_b * f_r[i];
    r.residual_deg[i] = std::atan2(f_b[i].cross(predicted).norm(), f_b[i].dot(predicted)) * kRadToDeg;
    worst = std::max(worst, r.residual_deg[i]);
  }
  r.good = worst <= s.good_residual_deg;
  r.verdict = (r.good ? "good: " : "poor: ") + std::string("largest residual ") + fmt(worst, 3) +
              " deg, magnitude spread " + fmt(r.magnitude_spread * 100.0, 3) + " %";
  return r;
}

}  // namespace rotahrs
