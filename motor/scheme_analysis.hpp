#pragma once
// First-order error analysis of a rotary scheme (static vehicle, table frame
// aligned with n): how a gyro error turns into attitude error over one cycle.
//   phi_dot = -C_b_n * dw_b        (attitude error in n, E/N/U)
// Bias: dw = b. Scale factor/misalignment: dw = dK * w_table_b.
// Lets a user judge a scheme before running it (`rotahrs scheme-check`).
#include <array>
#include <string>
#include <vector>

#include "core/frames.hpp"
#include "motor/scheme.hpp"

namespace rotahrs::motor {

struct ErrorResponse {
  std::string source;  // e.g. "bias x", "dK[y][z]"
  Vec3 peak_abs;       // largest |phi| per n axis over the cycle, in deg per unit error
  Vec3 end_of_cycle;   // phi at the cycle end, deg per unit error
};

struct SchemeAnalysis {
  double cycle_s = 0.0;
  Mat3 integral_C_r_d_s;            // integral of C_b_n over one cycle, s
  std::vector<ErrorResponse> bias;  // per 1 deg/h about each body axis
  std::vector<ErrorResponse> dK;    // per 1e-3 (0.1 % or 0.057 deg) in each dK[i][j]
};

// intervals_per_step: Simpson intervals (even) per scheme step.
SchemeAnalysis analyse_scheme(const RotaryScheme& scheme, int intervals_per_step = 2000);

// Attitude error trajectory in n (rad) over one cycle for a constant gyro
// bias (rad/s) and dK, at the Simpson nodes. Used by analyse_scheme and by
// `scheme-check` for a combined error budget.
struct ErrorTrajectory {
  std::vector<double> t_s;
  std::vector<Vec3> phi_n_rad;
};
ErrorTrajectory propagate_first_order(const RotaryScheme& scheme, const Vec3& bias_rad_s, const Mat3& dK,
                                      int intervals_per_step = 2000);

}  // namespace rotahrs::motor
