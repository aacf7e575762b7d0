#pragma once
// Truth for the vehicle's own angular motion (no translation: the IMU sits at
// the turning point, so the specific force is gravity alone).
#include <string>
#include <vector>

#include "core/frames.hpp"

namespace rotahrs::sensors {

struct MotionWaypoint {
  double t_s = 0.0;
  Attitude attitude;  // deg
};

struct VehicleMotionSettings {
  enum class Kind { kStatic, kSwing, kScript };
  Kind kind = Kind::kStatic;
  Attitude initial;                       // deg; static attitude, swing centre
  double swing_amplitude_deg = 15.0;      // heading swing +-amplitude (deg)
  double swing_frequency_hz = 0.1;        // heading swing frequency (Hz)
  std::vector<MotionWaypoint> waypoints;  // script: attitude at times, smooth in between
};

// Empty when usable, else the reason naming the field.
std::string validate(const VehicleMotionSettings& s);

struct VehicleState {
  Mat3 C_d_n;
  Vec3 w_nd_d_rad_s;  // vehicle angular rate relative to n, in d
};

class VehicleMotion {
 public:
  explicit VehicleMotion(VehicleMotionSettings settings);
  VehicleState at(double t_s) const;

 private:
  // Euler angles (rad, ENU yaw) and their time derivatives at t.
  void euler_at(double t_s, Euler& e, Euler& rate) const;
  VehicleMotionSettings s_;
};

}  // namespace rotahrs::sensors
