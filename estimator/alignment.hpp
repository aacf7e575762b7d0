#pragma once
// Initial alignment (levelling) of the vehicle from accelerometers.
//
// The specific force is averaged in the vehicle frame d, f_d = C_b_d f_b with
// C_b_d = C_r_d(table) C_b_r. For a vehicle at rest f_d is gravity, constant,
// while an accelerometer bias fixed in b is turned by the table: averaged over
// whole rotation cycles (integral of C_r_d = 0) it cancels. A static window
// keeps the bias: 5 mg tilts the answer by about 0.29 deg.
//
// The same window measures that bias: f_b = C_d_b g_d + b_b, so with
// M = mean(C_d_b) the means obey mean f_b = M g_d + b_b and
// mean f_d = g_d + M^T b_b, whence (I - M M^T) b_b = mean f_b - M mean f_d.
// Over whole cycles M is near zero and b_b is all but mean f_b; with the
// table held M is a rotation, I - M M^T is singular and the bias is not
// separable from the tilt (docs/estimator.md sec. 4.5).
#include "core/frames.hpp"

namespace rotahrs {

struct LevelEstimate {
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
  double averaged_s = 0.0;  // s of data in the mean
  Vec3 mean_f_d_m_s2;       // mean specific force in d
};

// The accelerometer bias the window separated from gravity.
struct LevelBias {
  Vec3 accel_bias_b_m_s2 = Vec3::Zero();  // b frame, m/s^2; zero where not separable
  // Smallest eigenvalue of I - M M^T, -: 1 over whole cycles, 0 with the
  // table held (bias unobservable); the bias's noise grows as 1/sqrt of it.
  double bias_separation = 0.0;
};

class Leveller {
 public:
  explicit Leveller(const Mat3& C_b_r = Mat3::Identity()) : C_b_r_(C_b_r) {}
  void reset();
  // One accelerometer sample (mean over dt_s) and the table angles at its time.
  void add(const Vec3& accel_m_s2, const TableAngles& table, double dt_s);
  double averaged_s() const { return averaged_s_; }
  LevelEstimate estimate() const;
  // An eigen-solve: once, at the end of the window, not per record.
  LevelBias accel_bias() const;

 private:
  Mat3 C_b_r_;
  Vec3 sum_f_d_dt_ = Vec3::Zero();
  Vec3 sum_f_b_dt_ = Vec3::Zero();
  Mat3 sum_C_d_b_dt_ = Mat3::Zero();
  double averaged_s_ = 0.0;
};

// Vehicle pitch and roll (ENU, right-forward-up) from a mean specific force in d.
LevelEstimate level_vehicle(const Vec3& mean_f_d);

// Vehicle attitude from a levelling result and a heading (deg, compass).
Mat3 C_d_n_from_level(const LevelEstimate& level, double heading_deg);

// Expected 1-sigma tilt error (deg) of a levelling, per axis:
// whole-cycle averaging leaves the accelerometer white noise only,
// sigma = N / (g sqrt(T)); a static window adds the bias, b / g.
struct LevelAccuracy {
  double noise_deg = 0.0;
  double bias_deg = 0.0;
  double total_deg = 0.0;
};
// missing_s: time the window lost (gaps, samples whose table angles were a
// guess). Over whole cycles the bias cancels except over the lost time and
// the time the window ran on to make up for it: at most 2 x missing_s x bias
// over the averaged time.
LevelAccuracy expected_level_accuracy(double accel_noise_m_s2_rthz, double accel_bias_m_s2, double averaged_s,
                                      bool whole_cycles, double missing_s = 0.0, double g_m_s2 = 9.80665);

}  // namespace rotahrs
