#pragma once
// Installation-error calibration (docs/design.md sec. 7, paper sec. 4.1).
//
// The table holds the IMU in four directions about the inner axis (outer
// axis vertical). In each, the specific force is averaged. Opposite
// directions give the accelerometer bias (gravity flips, bias does not);
// bias-free magnitudes and the known directions give r-frame vectors; Wahba's
// problem, solved by SVD with the determinant correction, gives C_b_r. The
// four vectors span a plane only (rank 2); orthogonality fixes the third axis.
//
// The vehicle must be at rest and level (a calibration stand), or its tilt
// given: f_d = C_n_d [0, 0, g].
#include <array>
#include <stdexcept>
#include <string>

#include "core/frames.hpp"

namespace rotahrs {

// What the table reports about one dwell.
struct CalibrationDwell {
  TableAngles table;            // encoder angles during the dwell, rad
  TableAngles commanded;        // where the procedure sent the table, rad
  Vec3 mean_accel_m_s2;         // mean specific force f_b
  Vec3 mean_gyro_rad_s;         // mean body rate (table still: Earth rate + bias)
  double accel_std_m_s2 = 0.0;  // RMS deviation of f_b samples from their mean
  double averaged_s = 0.0;      // dwell length used, s
};

struct InstallCalibrationSettings {
  double min_dwell_s = 2.0;                  // s; shorter dwells are refused
  double max_table_error_deg = 0.2;          // encoder vs commanded: table not settled beyond this
  double max_mean_rate_deg_s = 0.1;          // |mean gyro| beyond this: table or vehicle turning
  double max_accel_std_m_s2 = 0.05;          // sample spread beyond this: vehicle moving (m/s^2)
  double max_magnitude_spread = 0.002;       // relative spread of bias-free |f_b|: inconsistent beyond
  double max_bias_disagreement_m_s2 = 0.01;  // the two opposite pairs' bias estimates differ beyond
  double rank_ratio_min = 0.1;               // second/first singular value: rank < 2 below
  double good_residual_deg = 0.05;           // verdict "good" when every residual is below
  Vec3 f_d_unit = Vec3::UnitZ();             // direction of gravity in d (vehicle level: +z)
};

struct InstallCalibrationResult {
  Mat3 C_b_r = Mat3::Identity();
  Euler euler;                           // C_b_r as 3-1-2 angles (rad)
  Vec3 accel_bias_m_s2 = Vec3::Zero();   // estimated accelerometer bias, b frame
  std::array<double, 4> residual_deg{};  // angle between bias-free f_b and C_r_b f_r per dwell
  double magnitude_spread = 0.0;         // (max - min) / mean of bias-free |f_b|
  double bias_disagreement_m_s2 = 0.0;   // |b(0,180) - b(90,270)|
  double singular_ratio = 0.0;           // s2 / s1 of B
  bool good = false;                     // every residual below the setting
  std::string verdict;                   // one line for a human
};

// Throws CalibrationError with the reason when the data cannot give a sound
// answer (table not settled, vehicle moving, inconsistent magnitudes or bias,
// degenerate geometry, dwell too short).
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Collects one dwell's samples (pure: the daemon feeds it from its estimator
// thread, the simulator from the simulated rig).
class DwellAverager {
 public:
  void add(const Vec3& accel_m_s2, const Vec3& gyro_rad_s, const TableAngles& table, double dt_s);
  CalibrationDwell finish(const TableAngles& commanded) const;
  double averaged_s() const { return t_s_; }

 private:
  Vec3 sum_f_ = Vec3::Zero(), sum_w_ = Vec3::Zero();
  double sum_f2_ = 0.0;  // sum of |f|^2 dt, for the spread
  double sum_z_ = 0.0, sum_y_ = 0.0, t_s_ = 0.0;
};

// dwells[0..3] must be at inner angles 0, 90, 180, 270 deg (any order is not
// accepted: opposite pairs are (0, 2) and (1, 3)).
InstallCalibrationResult calibrate_installation(const std::array<CalibrationDwell, 4>& dwells,
                                                const InstallCalibrationSettings& settings = {});

// The four directions the procedure visits, in order (outer axis at 0, inner
// at 0, 90, 180, -90 deg: the last is 270 deg reached without crossing 180).
std::array<TableAngles, 4> calibration_directions();

}  // namespace rotahrs
