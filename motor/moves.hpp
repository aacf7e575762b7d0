#pragma once
// Point-to-point table moves with holds, as a trajectory of time: the
// installation calibration's directions, parking, homing. Each move uses the
// same raised-cosine profile as the scheme steps, and goes the way the angle
// values say (never the "short way" through +-180: cables only unwind).
#include <vector>

#include "core/frames.hpp"
#include "motor/scheme.hpp"

namespace rotahrs::motor {

class MovePlan {
 public:
  explicit MovePlan(const TableAngles& start = {});
  // Moves both gimbals to target over duration_s (> 0), together.
  void move_to(const TableAngles& target, double duration_s);
  void hold(double duration_s);
  double duration_s() const { return t_end_s_; }
  const TableAngles& end_angles() const { return end_; }
  // Commanded state at t (before 0: the start; after the end: held).
  GimbalState at(double t_s) const;

 private:
  struct Segment {
    double t0_s, duration_s;
    TableAngles from, to;
  };
  std::vector<Segment> segments_;
  TableAngles start_, end_;
  double t_end_s_ = 0.0;
};

// Duration for a move of the given size at a peak rate (raised cosine: the
// peak rate is twice the mean), at least min_s.
double move_duration_s(const TableAngles& from, const TableAngles& to, double peak_rate_rad_s, double min_s = 0.5);
// The largest angular acceleration of such a move, of any size: pi
// peak_rate / min_s, at the size whose duration is just min_s, rad/s^2.
double move_accel_max_rad_s2(double peak_rate_rad_s, double min_s = 0.5);

// The installation calibration as a table procedure: from home, visit each
// direction, settle, dwell (the window where samples are averaged), and come
// home. Windows are [start_s, end_s] in plan time.
struct DwellWindow {
  TableAngles commanded;
  double start_s = 0.0, end_s = 0.0;
};
struct CalibrationPlan {
  MovePlan plan;
  std::vector<DwellWindow> windows;
};
CalibrationPlan make_calibration_plan(const std::vector<TableAngles>& directions, double settle_s, double dwell_s,
                                      double peak_rate_rad_s);

}  // namespace rotahrs::motor
