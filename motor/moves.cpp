#include "motor/moves.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rotahrs::motor {

MovePlan::MovePlan(const TableAngles& start) : start_(start), end_(start) {}

void MovePlan::move_to(const TableAngles& target, double duration_s) {
  if (!(duration_s > 0.0)) throw std::invalid_argument("move duration must be > 0");
  segments_.push_back({t_end_s_, duration_s, end_, target});
  end_ = target;
  t_end_s_ += duration_s;
}

void MovePlan::hold(double duration_s) {
  if (!(duration_s >= 0.0)) throw std::invalid_argument("hold duration must be >= 0");
  t_end_s_ += duration_s;
}

GimbalState MovePlan::at(double t_s) const {
  GimbalState g;
  g.angles = start_;
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const Segment& s = segments_[i];
    if (t_s < s.t0_s) break;
    g.step_index = i;
    const double u = (t_s - s.t0_s) / s.duration_s;
    if (u >= 1.0) {
      g.angles = s.to;
      g.outer_z_rate_rad_s = g.inner_y_rate_rad_s = 0.0;
      g.outer_z_accel_rad_s2 = g.inner_y_accel_rad_s2 = 0.0;
      g.step_phase = 1.0;
      continue;
    }
    const ProfilePoint p = raised_cosine(u);
    const double dz = s.to.outer_z_rad - s.from.outer_z_rad, dy = s.to.inner_y_rad - s.from.inner_y_rad;
    g.angles = {s.from.outer_z_rad + dz * p.fraction, s.from.inner_y_rad + dy * p.fraction};
    g.outer_z_rate_rad_s = dz * p.d_fraction_du / s.duration_s;
    g.inner_y_rate_rad_s = dy * p.d_fraction_du / s.duration_s;
    g.outer_z_accel_rad_s2 = dz * p.d2_fraction_du2 / (s.duration_s * s.duration_s);
    g.inner_y_accel_rad_s2 = dy * p.d2_fraction_du2 / (s.duration_s * s.duration_s);
    g.step_phase = u;
    break;
  }
  return g;
}

double move_duration_s(const TableAngles& from, const TableAngles& to, double peak_rate_rad_s, double min_s) {
  const double travel =
      std::max(std::abs(to.outer_z_rad - from.outer_z_rad), std::abs(to.inner_y_rad - from.inner_y_rad));
  // Raised cosine: peak rate = 2 * travel / duration.
  return std::max(min_s, 2.0 * travel / peak_rate_rad_s);
}

double move_accel_max_rad_s2(double peak_rate_rad_s, double min_s) {
  // 2 pi travel / duration^2 with duration = max(min_s, 2 travel / peak_rate)
  // grows with travel to the size at min_s, then falls as 1 / travel.
  return kPi * peak_rate_rad_s / min_s;
}

CalibrationPlan make_calibration_plan(const std::vector<TableAngles>& directions, double settle_s, double dwell_s,
                                      double peak_rate_rad_s) {
  if (!(dwell_s > 0.0) || !(settle_s >= 0.0) || !(peak_rate_rad_s > 0.0))
    throw std::invalid_argument("calibration plan: dwell_s > 0, settle_s >= 0 and peak rate > 0 required");
  CalibrationPlan c;
  TableAngles at{};
  for (const TableAngles& d : directions) {
    const double travel = std::max(std::abs(d.outer_z_rad - at.outer_z_rad), std::abs(d.inner_y_rad - at.inner_y_rad));
    if (travel > 0.0) c.plan.move_to(d, move_duration_s(at, d, peak_rate_rad_s));
    c.plan.hold(settle_s);
    const double start = c.plan.duration_s();
    c.plan.hold(dwell_s);
    c.windows.push_back({d, start, c.plan.duration_s()});
    at = d;
  }
  const TableAngles home{};
  if (std::abs(at.outer_z_rad) + std::abs(at.inner_y_rad) > 0.0)
    c.plan.move_to(home, move_duration_s(at, home, peak_rate_rad_s));
  return c;
}

}  // namespace rotahrs::motor
