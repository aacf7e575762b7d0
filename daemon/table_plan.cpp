#include "daemon/table_plan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "motor/moves.hpp"

namespace rotahrs::daemon {

motor::GimbalState evaluate(const TablePlan& plan, const motor::Sequencer& seq, double t_s) {
  motor::GimbalState g;
  switch (plan.kind) {
    case TablePlan::Kind::kHold:
      g.angles = plan.from;
      return g;
    case TablePlan::Kind::kScheme:
      return seq.at(std::max(0.0, t_s - plan.t0_s));
    case TablePlan::Kind::kMove: {
      const double u = plan.duration_s > 0.0 ? std::clamp((t_s - plan.t0_s) / plan.duration_s, 0.0, 1.0) : 1.0;
      const motor::ProfilePoint p = motor::raised_cosine(u);
      const double dz = plan.to.outer_z_rad - plan.from.outer_z_rad, dy = plan.to.inner_y_rad - plan.from.inner_y_rad;
      const bool moving = u > 0.0 && u < 1.0;
      g.angles = {plan.from.outer_z_rad + p.fraction * dz, plan.from.inner_y_rad + p.fraction * dy};
      g.outer_z_rate_rad_s = moving ? p.d_fraction_du * dz / plan.duration_s : 0.0;
      g.inner_y_rate_rad_s = moving ? p.d_fraction_du * dy / plan.duration_s : 0.0;
      const double T2 = plan.duration_s * plan.duration_s;
      g.outer_z_accel_rad_s2 = moving ? p.d2_fraction_du2 * dz / T2 : 0.0;
      g.inner_y_accel_rad_s2 = moving ? p.d2_fraction_du2 * dy / T2 : 0.0;
      g.step_phase = u;
      return g;
    }
  }
  return g;
}

double rest_time_s(const TablePlan& plan, const motor::Sequencer& seq, double t_s) {
  if (t_s < plan.t0_s) return t_s;  // not started: still at rest
  switch (plan.kind) {
    case TablePlan::Kind::kHold:
      return t_s;
    case TablePlan::Kind::kScheme:
      return plan.t0_s + seq.turn_end_s(t_s - plan.t0_s);
    case TablePlan::Kind::kMove:
      return std::max(t_s, plan.t0_s + plan.duration_s);
  }
  return t_s;
}

TableSegment commanded_segment(const PlanPair& pair, const motor::Sequencer& seq, double t_s, std::int64_t t0_ns) {
  const bool before = t_s < pair.switch_s;
  const TablePlan& plan = pair.plan_at(t_s);
  TableSegment seg;
  switch (plan.kind) {
    case TablePlan::Kind::kScheme:
      seg = seq.segment(std::max(0.0, t_s - plan.t0_s), motor::plan_ns(t0_ns, plan.t0_s));
      break;
    case TablePlan::Kind::kMove:
    case TablePlan::Kind::kHold: {
      // A move rests at its target, a hold where it is, until the next switch.
      const bool move = plan.kind == TablePlan::Kind::kMove;
      // The plan in force since the switch starts there (a hold's t0_s may predate it).
      const double start_s = before ? plan.t0_s : std::max(plan.t0_s, pair.switch_s);
      seg.t0_ns = motor::plan_ns(t0_ns, move ? plan.t0_s : start_s);
      seg.end_ns = std::numeric_limits<std::int64_t>::max();
      seg.duration_s = move ? plan.duration_s : 0.0;
      seg.from = plan.from;
      if (move) seg.delta = {plan.to.outer_z_rad - plan.from.outer_z_rad, plan.to.inner_y_rad - plan.from.inner_y_rad};
      break;
    }
  }
  if (before) seg.end_ns = std::min(seg.end_ns, motor::plan_ns(t0_ns, pair.switch_s));
  return seg;
}

TablePlan move_plan(const TableAngles& from, const TableAngles& to, double t0_s, double max_rate_rad_s) {
  // The calibration's moves' duration: its floor bounds the acceleration
  // of short moves, which the estimator's table-angle 1-sigma relies on.
  return {TablePlan::Kind::kMove, t0_s, from, to, motor::move_duration_s(from, to, max_rate_rad_s)};
}

}  // namespace rotahrs::daemon
