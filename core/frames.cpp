#include "core/frames.hpp"

#include <algorithm>
#include <cmath>

namespace rotahrs {

Mat3 Rx(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}

Mat3 Ry(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}

Mat3 Rz(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Euler euler_from_dcm(const Mat3& C) {
  // asin loses precision near +-90 deg; clamp guards rounding above 1.
  const double c32 = std::clamp(C(2, 1), -1.0, 1.0);
  Euler e;
  e.pitch_rad = std::asin(c32);
  e.roll_rad = std::atan2(-C(2, 0), C(2, 2));
  e.yaw_rad = std::atan2(-C(0, 1), C(1, 1));
  return e;
}

Mat3 dcm_from_euler(const Euler& e) { return Rz(e.yaw_rad) * Rx(e.pitch_rad) * Ry(e.roll_rad); }

double heading_deg_from_yaw(double yaw_rad) {
  double h = -yaw_rad * kRadToDeg;
  // atan2 gives yaw in [-pi, pi]: fmod only for anything else.
  if (std::abs(h) > 360.0) h = std::fmod(h, 360.0);
  if (h < 0.0) h += 360.0;
  // fmod of a tiny negative value can round to exactly 360.
  return h >= 360.0 ? 0.0 : h;
}

double yaw_rad_from_heading(double heading_deg) { return -heading_deg * kDegToRad; }

double wrap_deg_180(double a) {
  double w = std::fmod(a + 180.0, 360.0);
  if (w < 0.0) w += 360.0;
  return w - 180.0;
}

Attitude attitude_from_dcm(const Mat3& C_d_n) {
  const Euler e = euler_from_dcm(C_d_n);
  return {e.pitch_rad * kRadToDeg, e.roll_rad * kRadToDeg, heading_deg_from_yaw(e.yaw_rad)};
}

Mat3 dcm_from_attitude(const Attitude& a) {
  return dcm_from_euler({a.pitch_deg * kDegToRad, a.roll_deg * kDegToRad, yaw_rad_from_heading(a.heading_deg)});
}

Mat3 C_r_d(const TableAngles& a) { return Rz(a.outer_z_rad) * Ry(a.inner_y_rad); }

Vec3 earth_rate_n_rad_s(double latitude_rad) {
  return {0.0, kEarthRate_rad_s * std::cos(latitude_rad), kEarthRate_rad_s * std::sin(latitude_rad)};
}

double normal_gravity_m_s2(double latitude_rad) {
  constexpr double g_equator = 9.7803253359;
  constexpr double k = 0.00193185265241;
  constexpr double e2 = 0.00669437999013;
  const double s2 = std::sin(latitude_rad) * std::sin(latitude_rad);
  return g_equator * (1.0 + k * s2) / std::sqrt(1.0 - e2 * s2);
}

Quat quat_from_rotation_vector(const Vec3& phi) {
  const double a2 = phi.squaredNorm();
  double c, s_over_a;
  if (a2 < 1e-3) {
    // Series through a^6: the first dropped term is below 1e-19 for
    // |phi| < 0.03 rad (every sample of a 45 deg/s table at >= 30 Hz), it is
    // cheaper than sin/cos, and it keeps sin(a/2)/a exact as a -> 0.
    c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0 - a2 * a2 * a2 / 46080.0;
    s_over_a = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0 - a2 * a2 * a2 / 645120.0;
  } else {
    const double a = std::sqrt(a2);
    c = std::cos(0.5 * a);
    s_over_a = std::sin(0.5 * a) / a;
  }
  return Quat(c, s_over_a * phi.x(), s_over_a * phi.y(), s_over_a * phi.z());
}

}  // namespace rotahrs
