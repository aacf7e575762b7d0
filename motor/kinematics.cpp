#include "motor/kinematics.hpp"

namespace rotahrs::motor {

Vec3 table_body_rate_rad_s(const GimbalState& g, const Mat3& C_b_r) {
  const Vec3 w_dr_r = Ry(g.angles.inner_y_rad).transpose() * Vec3(0.0, 0.0, g.outer_z_rate_rad_s) +
                      Vec3(0.0, g.inner_y_rate_rad_s, 0.0);
  return C_b_r.transpose() * w_dr_r;
}

}  // namespace rotahrs::motor
