#pragma once
// What the table is told to do, as a function of time: run the rotary
// scheme, hold, or move smoothly to a target. The motor thread commands from
// it; the simulated table and IMU share it as their truth, so the IMU senses
// exactly the motion that was commanded. A plan change takes effect at a
// switch time in the future (a millisecond ahead, or where the turn in
// progress ends), so no reader ever evaluated the old plan past the switch.
#include <cstdint>

#include "daemon/seqlock.hpp"
#include "motor/scheme.hpp"

namespace rotahrs::daemon {

struct TablePlan {
  enum class Kind : std::int64_t { kHold, kScheme, kMove };
  Kind kind = Kind::kHold;
  double t0_s = 0.0;        // scheme start or move start (daemon time), s
  TableAngles from;         // hold angles, or move start, rad
  TableAngles to;           // move target, rad
  double duration_s = 0.0;  // move duration, s
};

// Commanded state at t_s. The scheme starts at home at t0_s.
motor::GimbalState evaluate(const TablePlan& plan, const motor::Sequencer& seq, double t_s);
// The first time at or after t_s at which the plan has the table at rest: the
// end of the scheme turn or of the move in progress, else t_s.
double rest_time_s(const TablePlan& plan, const motor::Sequencer& seq, double t_s);
// Move both gimbals to `to` with a raised-cosine profile whose peak rate is at most max_rate_rad_s.
TablePlan move_plan(const TableAngles& from, const TableAngles& to, double t0_s, double max_rate_rad_s);

// The plan in force before and after a switch time.
struct PlanPair {
  TablePlan before, after;
  double switch_s = 0.0;
  const TablePlan& plan_at(double t_s) const { return t_s < switch_s ? before : after; }
  motor::GimbalState at(const motor::Sequencer& seq, double t_s) const { return evaluate(plan_at(t_s), seq, t_s); }
  // `next` takes over at at_s; before it, the plan in force just before at_s
  // (a pending switch at or after at_s is dropped, so nothing runs ahead of its time).
  PlanPair then(const TablePlan& next, double at_s) const { return {at_s <= switch_s ? before : after, next, at_s}; }
};

// The segment of the pair's plan in force at t_s (daemon time from t0_ns),
// as the estimator takes it (TableStatus::commanded): a scheme's step, a
// move or a hold, cut at the switch when it comes before the plan's own end.
// A scheme plan is taken from its start on, as the motor thread switches to it.
TableSegment commanded_segment(const PlanPair& plan, const motor::Sequencer& seq, double t_s, std::int64_t t0_ns);

// The PlanPair the motor thread writes and the simulated IMU and table read
// (both real-time threads: a store takes nanoseconds, so readers just retry).
using SharedPlan = Seqlocked<PlanPair>;

}  // namespace rotahrs::daemon
