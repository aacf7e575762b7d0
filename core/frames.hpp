#pragma once
// Frames, rotations and the Euler/heading convention of docs/design.md sec. 2.
//
// n: local level East-North-Up. b: IMU body (x right, y forward, z up).
// r: table inner platform, d: vehicle body (parallel to r at zero encoder
// angles). C_a_b maps a vector from frame a into frame b (the paper's C_a^b, docs/design.md sec. 2.2).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <concepts>
#include <type_traits>

namespace rotahrs {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;
inline constexpr double kEarthRate_rad_s = 7.2921151467e-5;
inline constexpr double kDegPerHourToRadPerSec = kDegToRad / 3600.0;

// Elementary rotations (frame rotated by +angle about the axis, right-handed):
// Rz(a) * v rotates v counter-clockwise about z.
Mat3 Rx(double angle_rad);
Mat3 Ry(double angle_rad);
Mat3 Rz(double angle_rad);

Mat3 skew(const Vec3& v);

// 3-1-2 Euler angles: C = Rz(yaw) * Rx(pitch) * Ry(roll). yaw is the ENU
// angle, counter-clockwise from north; heading (compass) is -yaw.
struct Euler {
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
  double yaw_rad = 0.0;
};

Euler euler_from_dcm(const Mat3& C_b_n);
Mat3 dcm_from_euler(const Euler& e);

// Compass heading in [0, 360) deg, clockwise from north, from the ENU yaw.
double heading_deg_from_yaw(double yaw_rad);
double yaw_rad_from_heading(double heading_deg);
// Wraps an angle difference into [-180, 180) deg.
double wrap_deg_180(double angle_deg);

// Vehicle attitude as a user reads it.
struct Attitude {
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  double heading_deg = 0.0;
};
Attitude attitude_from_dcm(const Mat3& C_d_n);
Mat3 dcm_from_attitude(const Attitude& a);

// Table geometry (y-z table): outer axis z fixed to the vehicle, inner axis y
// carried by the outer gimbal. C_r_d = Rz(outer_z) * Ry(inner_y).
struct TableAngles {
  double outer_z_rad = 0.0;
  double inner_y_rad = 0.0;
  bool operator==(const TableAngles&) const = default;
};
Mat3 C_r_d(const TableAngles& a);

// A type's one field list, for records: T is the type, possibly const.
template <typename T, typename U>
concept FieldsOf = std::same_as<std::remove_const_t<T>, U>;

// Field lists: the record log encodes, decodes and compares through these.
// Each binds every member by a structured binding, so a member added to the
// struct without a line here fails to compile.
template <FieldsOf<Attitude> T, typename F>
void for_each_field(T& a, F&& f) {
  auto& [pitch_deg, roll_deg, heading_deg] = a;
  f("pitch_deg", pitch_deg), f("roll_deg", roll_deg), f("heading_deg", heading_deg);
}
template <FieldsOf<TableAngles> T, typename F>
void for_each_field(T& a, F&& f) {
  auto& [outer_z_rad, inner_y_rad] = a;
  f("outer_z_rad", outer_z_rad), f("inner_y_rad", inner_y_rad);
}

// Earth rate in n (ENU) at a latitude.
Vec3 earth_rate_n_rad_s(double latitude_rad);
// WGS-84 normal gravity at sea level (Somigliana), m/s^2.
double normal_gravity_m_s2(double latitude_rad);

// Rotation vector to unit quaternion, accurate for tiny angles too.
Quat quat_from_rotation_vector(const Vec3& phi_rad);

}  // namespace rotahrs
