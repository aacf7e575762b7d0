#include "daemon/table_plan.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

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
      g.step_phase = u;
      return g;
    }
  }
  return g;
}

double rest_time_s(const TablePlan& plan, const motor::Sequencer& seq, double t_s) {
  if (t_s < plan.t0_s) return t_s;  // not started: still at rest
  switch (plan.kind) {
    case TablePlan::Kind::kHold: return t_s;
    case TablePlan::Kind::kScheme: return plan.t0_s + seq.turn_end_s(t_s - plan.t0_s);
    case TablePlan::Kind::kMove: return std::max(t_s, plan.t0_s + plan.duration_s);
  }
  return t_s;
}

TablePlan move_plan(const TableAngles& from, const TableAngles& to, double t0_s, double max_rate_rad_s) {
  const double distance_rad =
      std::max(std::abs(to.outer_z_rad - from.outer_z_rad), std::abs(to.inner_y_rad - from.inner_y_rad));
  // The raised cosine peaks at twice the mean rate.
  return {TablePlan::Kind::kMove, t0_s, from, to, 2.0 * distance_rad / max_rate_rad_s};
}

namespace {

void pack(const TablePlan& p, std::uint64_t* w) {
  w[0] = static_cast<std::uint64_t>(p.kind);
  const double d[6] = {p.t0_s, p.from.outer_z_rad, p.from.inner_y_rad, p.to.outer_z_rad, p.to.inner_y_rad, p.duration_s};
  for (int i = 0; i < 6; ++i) w[1 + i] = std::bit_cast<std::uint64_t>(d[i]);
}

TablePlan unpack(const std::uint64_t* w) {
  auto d = [&](int i) { return std::bit_cast<double>(w[1 + i]); };
  return {static_cast<TablePlan::Kind>(w[0]), d(0), {d(1), d(2)}, {d(3), d(4)}, d(5)};
}

}  // namespace

void SharedPlan::store(const PlanPair& p) {
  std::uint64_t w[kWords];
  pack(p.before, w);
  pack(p.after, w + 7);
  w[14] = std::bit_cast<std::uint64_t>(p.switch_s);
  const std::uint64_t s = seq_.load(std::memory_order_relaxed);
  seq_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  for (int i = 0; i < kWords; ++i) words_[i].store(w[i], std::memory_order_relaxed);
  seq_.store(s + 2, std::memory_order_release);
}

PlanPair SharedPlan::load() const {
  std::uint64_t w[kWords];
  for (;;) {
    const std::uint64_t s0 = seq_.load(std::memory_order_acquire);
    if (s0 & 1u) continue;  // the single writer is mid-store: a few ns
    for (int i = 0; i < kWords; ++i) w[i] = words_[i].load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (seq_.load(std::memory_order_relaxed) == s0) break;
  }
  return {unpack(w), unpack(w + 7), std::bit_cast<double>(w[14])};
}

}  // namespace rotahrs::daemon
