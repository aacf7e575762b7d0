#pragma once
// The rotary scheme as data (docs/design.md sec. 5), the raised-cosine step
// profile, and a sequencer that gives commanded gimbal angles and rates at any
// time. Pure computation; the stepper hardware lives elsewhere.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "core/frames.hpp"
#include "core/samples.hpp"

namespace rotahrs::motor {

enum class Gimbal { kOuterZ, kInnerY };

struct SchemeStep {
  Gimbal gimbal = Gimbal::kOuterZ;
  int sense = +1;            // +1 or -1, right-handed about the gimbal axis
  double angle_deg = 180.0;  // magnitude of the turn, deg
  double duration_s = 8.0;   // duration of the turn, s
  double dwell_s = 0.0;      // rest after the turn, s
};

struct RotaryScheme {
  std::vector<SchemeStep> steps;

  // The 16-step, 128 s scheme of docs/design.md sec. 5.2: 180 deg steps of step_duration_s.
  static RotaryScheme paper16(double step_duration_s = 8.0);
  // A scheme from tokens such as "z+ y+ z- y-": gimbal letter, then sense.
  // Throws std::invalid_argument naming the bad token.
  static RotaryScheme parse(const std::vector<std::string>& tokens, double angle_deg, double step_duration_s,
                            double dwell_s);
  // parse() and validate(): the one reader of a scheme written as tokens
  // (the scenarios' scheme.steps, the daemon's motor.scheme). Throws
  // std::invalid_argument naming the bad token, or why the scheme is unusable.
  static RotaryScheme from_tokens(const std::vector<std::string>& tokens, double angle_deg, double step_duration_s,
                                  double dwell_s);

  double cycle_s() const;
  // The largest angular acceleration of any step's raised-cosine profile:
  // 2 pi angle / duration^2, rad/s^2.
  double accel_max_rad_s2() const;
  // Net gimbal angles after one cycle (deg); a closed scheme returns to zero.
  TableAngles net_angles() const;
  // Empty string when usable, else why not (empty, bad sense, non-positive
  // duration, angle, or a scheme that does not return home).
  std::string validate() const;
};

// A step as its token ("z+", "y-"): gimbal letter, then sense.
std::string step_token(const SchemeStep& step);

// Raised-cosine step: zero rate and zero acceleration at both ends.
// u in [0, 1] is the fraction of the step duration; returns the fraction of
// the step angle done and its derivative with respect to u.
struct ProfilePoint {
  double fraction = 0.0;           // of the step angle
  double d_fraction_du = 0.0;      // derivative with respect to u
  double d2_fraction_du2 = 0.0;    // second derivative: angular acceleration, lever-arm forces
  double fraction_integral = 0.0;  // integral of fraction over [0, u]: a velocity from a blended acceleration
};
ProfilePoint raised_cosine(double u);

struct GimbalState {
  TableAngles angles;  // commanded angles, rad
  double outer_z_rate_rad_s = 0.0;
  double inner_y_rate_rad_s = 0.0;
  // Angular accelerations: the tangential force on an IMU off the turning axes.
  double outer_z_accel_rad_s2 = 0.0;
  double inner_y_accel_rad_s2 = 0.0;
  std::size_t step_index = 0;  // step being executed (or dwelt after)
  double step_phase = 0.0;     // 0..1 through the turn; 1 while dwelling
  std::size_t cycle = 0;       // completed cycles
};

// Where a segment has the table at t_ns: before t0_ns at `from`, after the
// turn at from + delta, rad.
TableAngles segment_angles(const TableSegment& s, std::int64_t t_ns);
// Seconds to a segment's nanoseconds from an epoch (the plan's time zero).
std::int64_t plan_ns(std::int64_t epoch_ns, double t_s);

// Commanded table motion for a scheme repeated forever from t = 0.
class Sequencer {
 public:
  explicit Sequencer(RotaryScheme scheme);
  GimbalState at(double t_s) const;
  // When the turn in progress at t_s ends (rate and acceleration back to
  // zero); t_s itself while dwelling between turns.
  double turn_end_s(double t_s) const;
  // The step in progress at t_s (its turn and the dwell after it) as a
  // segment, for a scheme that started at home at epoch_ns: it ends where
  // the next step starts.
  TableSegment segment(double t_s, std::int64_t epoch_ns) const;
  const RotaryScheme& scheme() const { return scheme_; }
  double cycle_s() const { return cycle_s_; }

 private:
  RotaryScheme scheme_;
  // Where t_s (clamped at 0) falls: whole cycles done, time into this one, s, and the step.
  struct Place {
    double cycles = 0.0, in_cycle_s = 0.0;
    std::size_t step = 0;
  };
  Place place(double t_s) const;
  std::vector<double> step_start_s_;        // within a cycle
  std::vector<TableAngles> angles_before_;  // at each step start
  double cycle_s_ = 0.0;
};

}  // namespace rotahrs::motor
