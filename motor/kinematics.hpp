#pragma once
// Table kinematics: the body rate the table imposes on the IMU.
#include "core/frames.hpp"
#include "motor/scheme.hpp"

namespace rotahrs::motor {

// w_db_b = C_r_b * (Ry(ay)^T [0, 0, daz/dt] + [0, day/dt, 0])   (docs/design.md sec. 4.2)
Vec3 table_body_rate_rad_s(const GimbalState& g, const Mat3& C_b_r);

}  // namespace rotahrs::motor
