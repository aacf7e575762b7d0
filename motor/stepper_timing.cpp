#include "motor/stepper_timing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rotahrs::motor {

double StepperMechanics::rad_per_microstep() const { return 2.0 * kPi / microsteps_per_table_rev(); }

double raised_cosine_inverse(double fraction) {
  const double y = std::clamp(fraction, 0.0, 1.0);
  if (y <= 0.0) return 0.0;
  if (y >= 1.0) return 1.0;
  double lo = 0.0, hi = 1.0;
  double u = y;  // the profile is symmetric about (0.5, 0.5): a fair start
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const ProfilePoint p = raised_cosine(u);
    const double g = p.fraction - y;
    if (g == 0.0) return u;
    (g < 0.0 ? lo : hi) = u;
    const double newton = p.d_fraction_du > 0.0 ? u - g / p.d_fraction_du : lo - 1.0;
    u = (newton > lo && newton < hi) ? newton : 0.5 * (lo + hi);
  }
  return u;
}

StepPlan plan_step(const SchemeStep& step, double start_angle_rad, const StepperMechanics& m) {
  const double per = m.rad_per_microstep();
  const double a0 = start_angle_rad / per;  // microsteps, fractional
  const double a1 = (start_angle_rad + step.sense * step.angle_deg * kDegToRad) / per;
  StepPlan plan;
  plan.sense = step.sense >= 0 ? +1 : -1;
  plan.start_position = std::llround(a0);
  plan.duration_ns = std::llround(step.duration_s * 1e9);
  const std::int64_t end = std::llround(a1);
  const std::int64_t n = (end - plan.start_position) * plan.sense;
  if (n <= 0 || a1 == a0) return plan;
  plan.pulse_offsets_ns.reserve(static_cast<std::size_t>(n));
  for (std::int64_t k = 1; k <= n; ++k) {
    const double midpoint = static_cast<double>(plan.start_position + plan.sense * k) - 0.5 * plan.sense;
    const double u = raised_cosine_inverse((midpoint - a0) / (a1 - a0));
    plan.pulse_offsets_ns.push_back(std::llround(u * step.duration_s * 1e9));
  }
  plan.min_interval_ns = plan.pulse_offsets_ns.size() < 2 ? 0 : std::numeric_limits<std::int64_t>::max();
  for (std::size_t i = 1; i < plan.pulse_offsets_ns.size(); ++i) {
    plan.min_interval_ns = std::min(plan.min_interval_ns, plan.pulse_offsets_ns[i] - plan.pulse_offsets_ns[i - 1]);
  }
  return plan;
}

std::vector<StepPlan> plan_cycle(const RotaryScheme& scheme, Gimbal gimbal, const StepperMechanics& m) {
  std::vector<StepPlan> plans(scheme.steps.size());
  double angle_rad = 0.0;
  for (std::size_t i = 0; i < scheme.steps.size(); ++i) {
    const SchemeStep& st = scheme.steps[i];
    if (st.gimbal != gimbal) continue;
    plans[i] = plan_step(st, angle_rad, m);
    angle_rad += st.sense * st.angle_deg * kDegToRad;
  }
  return plans;
}

}  // namespace rotahrs::motor
