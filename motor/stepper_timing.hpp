#pragma once
// Step pulse times for a turn of the rotary scheme. The motor position is
// kept at the commanded angle rounded to the nearest microstep: the pulse
// into microstep p fires when the raised-cosine angle crosses the midpoint
// between p-1 and p (half a microstep of position error at most, instead of
// a whole one if pulses waited for p itself). Planned ahead of time (this
// allocates); the executor only reads the plan.
#include <cstdint>
#include <vector>

#include "motor/scheme.hpp"

namespace rotahrs::motor {

struct StepperMechanics {
  double full_steps_per_rev = 200.0;  // motor full steps per motor revolution (1.8 deg motor)
  unsigned microstepping = 16;        // driver microsteps per full step
  double gear_ratio = 1.0;            // motor revolutions per table revolution
  double microsteps_per_table_rev() const { return full_steps_per_rev * microstepping * gear_ratio; }
  double rad_per_microstep() const;
};

// u in [0, 1] with raised_cosine(u).fraction == fraction (clamped to [0, 1]).
// Safeguarded Newton: the profile is flat at both ends, where plain Newton
// overshoots.
double raised_cosine_inverse(double fraction);

struct StepPlan {
  int sense = +1;                              // table rotation sense of every pulse (+1 / -1)
  std::int64_t start_position = 0;             // microsteps before the turn (round(start angle))
  std::int64_t duration_ns = 0;                // the turn's duration; all pulses fall inside it
  std::vector<std::int64_t> pulse_offsets_ns;  // from the turn's start, non-decreasing
  std::int64_t min_interval_ns = 0;            // shortest gap between pulses (0 if < 2 pulses)
  std::int64_t end_position() const {
    return start_position + sense * static_cast<std::int64_t>(pulse_offsets_ns.size());
  }
};

// One turn starting at start_angle_rad (this gimbal's table angle).
StepPlan plan_step(const SchemeStep& step, double start_angle_rad, const StepperMechanics& mechanics);

// Plans for every step of one cycle of the scheme that moves this gimbal,
// in order, with start angles accumulated from zero; index i of the result
// is scheme step i (empty plan for steps of the other gimbal).
std::vector<StepPlan> plan_cycle(const RotaryScheme& scheme, Gimbal gimbal, const StepperMechanics& mechanics);

}  // namespace rotahrs::motor
