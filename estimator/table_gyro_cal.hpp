#pragma once
// Online gyro scale-factor and misalignment estimation with the table as the
// rate reference (docs/design.md sec. 9, "beyond the paper").
//
// Over one table step the encoders give the turn exactly: Delta alpha about
// an axis fixed in b (inner steps: r y; outer steps: Ry(ay)^T r z). The gyro
// integral over the same interval, less the Earth rate seen in b, is
//   G = (I + dK) theta + b T,   theta = Delta alpha * axis_b.
// Steps turn both ways equally, so a least-squares fit of [dK | b] over the
// steps of a cycle separates dK from the bias. Only the dK columns along
// turned axes are observable (the paper's scheme never turns about x, and x
// errors never matter to it); the fit leaves the others at zero.
//
// The fit is applied at cycle ends only (table home): the scale-factor and
// misalignment errors already in the attitude have cancelled there, so the
// switch leaves no step in the output.
//
// Pure computation, no allocation after construction.
#include <cstdint>

#include "core/frames.hpp"

namespace rotahrs {

struct TableGyroCalSettings {
  double rest_rate_rad_s = 0.5 * kDegToRad;       // table slower than this (from encoders) is at rest, rad/s
  double rest_hold_s = 0.2;                       // at rest this long ends a step, s
  double min_step_rad = 45.0 * kDegToRad;         // shorter turns are ignored, rad
  double max_cross_gimbal_rad = 0.5 * kDegToRad;  // the other gimbal may move this much in a step, rad
  double max_residual_rad = 0.02;                 // |G - theta| beyond this plus the fraction below: step rejected, rad
  double max_residual_fraction = 0.03;            // of the turn: room for dK itself (3 % ~ 1.7 deg misalignment), -
  int min_steps = 8;                              // steps needed before a first estimate
  double forget_per_cycle = 0.5;                  // weight kept of older steps at each cycle end, -
};
template <FieldsOf<TableGyroCalSettings> T, typename F>
void for_each_field(T& s, F&& f) {
  auto& [rest_rate_rad_s, rest_hold_s, min_step_rad, max_cross_gimbal_rad, max_residual_rad, max_residual_fraction,
         min_steps, forget_per_cycle] = s;
  f("rest_rate_rad_s", rest_rate_rad_s), f("rest_hold_s", rest_hold_s), f("min_step_rad", min_step_rad);
  f("max_cross_gimbal_rad", max_cross_gimbal_rad), f("max_residual_rad", max_residual_rad);
  f("max_residual_fraction", max_residual_fraction), f("min_steps", min_steps);
  f("forget_per_cycle", forget_per_cycle);
}

struct TableGyroCalState {
  bool estimate_valid = false;  // dK is in use
  std::uint64_t steps_used = 0;
  std::uint64_t steps_rejected = 0;
  std::uint64_t cycles = 0;  // estimates applied
};

class TableGyroCalibrator {
 public:
  TableGyroCalibrator(const TableGyroCalSettings& settings, const Mat3& C_b_r, const Vec3& w_ie_n_rad_s);

  // One IMU sample: raw gyro (mean rate over dt_s), encoder angles at the
  // sample's end, the current IMU attitude estimate (for the Earth rate).
  void add(const Vec3& raw_gyro_rad_s, double dt_s, const TableAngles& table, const Mat3& C_b_n);
  // The gyro missed part of the current step (an IMU gap, a clock jump):
  // its integral is incomplete, so the step is not used.
  void interrupt() { broken_ = true; }
  // Applies the latest fit; call when the table is home at a cycle end.
  void apply_at_cycle_end();
  // A new installation DCM: the turn axes in b change with it, so what was
  // fitted with the old one starts over.
  void set_installation(const Mat3& C_b_r);

  // (I + dK)^-1 * raw: the gyro with the estimated errors removed.
  Vec3 correct(const Vec3& raw_gyro_rad_s) const { return correction_ * raw_gyro_rad_s; }
  const Mat3& dK() const { return dK_; }
  const TableGyroCalState& state() const { return state_; }

 private:
  void close_step();

  TableGyroCalSettings s_;
  Mat3 C_b_r_;
  Vec3 w_ie_n_;
  // Current step.
  Vec3 integral_rad_ = Vec3::Zero();  // gyro integral less Earth rate, since the last rest
  double integral_s_ = 0.0;
  TableAngles start_{}, last_{};
  bool have_last_ = false;
  bool moving_ = false;
  bool broken_ = false;  // the current step lost samples
  double rest_s_ = 0.0;
  // Normal equations of Y = X Phi, X = [dK | b] (3x4), phi = [theta; T].
  Eigen::Matrix4d phi_phi_ = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 3, 4> y_phi_ = Eigen::Matrix<double, 3, 4>::Zero();
  std::uint64_t steps_in_fit_ = 0;
  Mat3 dK_ = Mat3::Zero();
  Mat3 correction_ = Mat3::Identity();
  TableGyroCalState state_;
};

}  // namespace rotahrs
