#include "motor/stepper_axis.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <stdexcept>

namespace rotahrs::motor {

std::int64_t MonotonicClock::now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void MonotonicClock::sleep_until_ns(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  // Absolute: an interrupted sleep resumes towards the same deadline.
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

StepperAxis::StepperAxis(const StepperAxisSettings& settings, StepLines& lines, StepClock& clock)
    : settings_(settings), lines_(lines), clock_(clock) {
  const StepperMechanics& m = settings_.mechanics;
  if (!(m.full_steps_per_rev > 0.0) || m.microstepping == 0 || !(m.gear_ratio > 0.0) ||
      !std::isfinite(m.microsteps_per_table_rev())) {
    throw std::invalid_argument("stepper: full_steps_per_rev, microstepping and gear_ratio must be > 0");
  }
  if (settings_.pulse_width_ns <= 0 || settings_.dir_setup_ns < 0 || settings_.late_threshold_ns < 0) {
    throw std::invalid_argument("stepper: pulse_width_ns must be > 0, dir_setup_ns and late_threshold_ns >= 0");
  }
  if (settings_.homing_sense != 1 && settings_.homing_sense != -1) {
    throw std::invalid_argument("stepper: homing_sense must be +1 or -1");
  }
  if (!(settings_.homing_rate_microsteps_s > 0.0) || !(settings_.homing_max_rev > 0.0)) {
    throw std::invalid_argument("stepper: homing_rate_microsteps_s and homing_max_rev must be > 0");
  }
}

void StepperAxis::set_sense(int sense) {
  if (sense == sense_) return;
  lines_.set_direction((sense > 0) != settings_.invert_direction);
  sense_ = sense;
  // The driver samples dir on the step edge: hold it for the setup time.
  earliest_next_edge_ns_ = std::max(earliest_next_edge_ns_, clock_.now_ns() + settings_.dir_setup_ns);
}

std::int64_t StepperAxis::pulse(std::int64_t deadline_ns, int sense) {
  clock_.sleep_until_ns(std::max(deadline_ns, earliest_next_edge_ns_));
  const std::int64_t t_on = clock_.now_ns();
  lines_.set_step(true);
  clock_.sleep_until_ns(t_on + settings_.pulse_width_ns);
  lines_.set_step(false);
  position_.fetch_add(sense, std::memory_order_relaxed);
  // Drivers need as long low as high before the next edge.
  earliest_next_edge_ns_ = clock_.now_ns() + settings_.pulse_width_ns;
  return t_on - deadline_ns;
}

MoveStats StepperAxis::execute(const StepPlan& plan, std::int64_t start_ns, const std::atomic<bool>* stop) {
  MoveStats stats;
  if (plan.pulse_offsets_ns.empty()) return stats;
  set_sense(plan.sense);
  for (const std::int64_t offset : plan.pulse_offsets_ns) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) {
      stats.stopped = true;
      break;
    }
    const std::int64_t late_ns = pulse(start_ns + offset, plan.sense);
    ++stats.pulses;
    stats.max_lateness_ns = std::max(stats.max_lateness_ns, late_ns);
    if (late_ns > settings_.late_threshold_ns) ++stats.late_pulses;
  }
  late_total_.fetch_add(stats.late_pulses, std::memory_order_relaxed);
  return stats;
}

std::int64_t StepperAxis::step_at(std::int64_t deadline_ns, int sense) {
  set_sense(sense);
  const std::int64_t late_ns = pulse(deadline_ns, sense);
  if (late_ns > settings_.late_threshold_ns) late_total_.fetch_add(1, std::memory_order_relaxed);
  return late_ns;
}

HomingResult StepperAxis::home(const std::atomic<bool>* stop) {
  HomingResult r;
  if (!lines_.has_home_switch()) return r;
  const auto max_pulses =
      static_cast<std::uint64_t>(std::ceil(settings_.homing_max_rev * settings_.mechanics.microsteps_per_table_rev() -
                                           1e-6));  // 1.1 * 3200 is 3520.0000000000005
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / settings_.homing_rate_microsteps_s));
  std::int64_t deadline = clock_.now_ns();
  const auto stopped = [&] { return stop != nullptr && stop->load(std::memory_order_relaxed); };
  // Already on the switch: leave it first, so the position is taken at the
  // same (active) edge every time.
  for (; lines_.home_switch_active() && r.pulses < max_pulses; ++r.pulses) {
    if (stopped()) return r;
    set_sense(-settings_.homing_sense);
    pulse(deadline += period_ns, -settings_.homing_sense);
  }
  for (; r.pulses < max_pulses; ++r.pulses) {
    if (stopped()) return r;
    if (lines_.home_switch_active()) {
      position_.store(settings_.home_position_microsteps, std::memory_order_relaxed);
      r.found = true;
      return r;
    }
    set_sense(settings_.homing_sense);
    pulse(deadline += period_ns, settings_.homing_sense);
  }
  return r;
}

}  // namespace rotahrs::motor
