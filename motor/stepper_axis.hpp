#pragma once
// One table axis driven by a step/dir stepper driver: executes planned turns
// with absolute deadlines, counts late pulses, keeps the microstep position
// (the open-loop encoder), and homes on an optional switch.
#include <atomic>
#include <cstdint>

#include "motor/stepper_lines.hpp"
#include "motor/stepper_timing.hpp"

namespace rotahrs::motor {

struct StepperAxisSettings {
  StepperMechanics mechanics;
  bool invert_direction = false;             // dir asserted means negative table rotation
  std::int64_t pulse_width_ns = 5'000;       // step asserted time; also the minimum gap after it
  std::int64_t dir_setup_ns = 20'000;        // dir stable before the next step edge
  std::int64_t late_threshold_ns = 200'000;  // a pulse this much after its deadline is late
  // Homing (only with a home switch).
  int homing_sense = -1;  // table sense to search the switch in
  double homing_rate_microsteps_s = 800.0;
  double homing_max_rev = 1.1;                // table revolutions searched before giving up
  std::int64_t home_position_microsteps = 0;  // position at the switch's active edge
};

struct MoveStats {
  std::uint64_t pulses = 0;
  std::uint64_t late_pulses = 0;
  std::int64_t max_lateness_ns = 0;
  bool stopped = false;  // the stop flag ended the move early
};

struct HomingResult {
  bool found = false;
  std::uint64_t pulses = 0;  // pulses spent searching (and backing off)
};

class StepperAxis {
 public:
  // Lines and clock must outlive the axis. Throws std::invalid_argument on
  // unusable settings.
  StepperAxis(const StepperAxisSettings& settings, StepLines& lines, StepClock& clock);

  void enable(bool on) { lines_.set_enable(on); }

  // Runs a turn whose pulse offsets count from start_ns (absolute, the
  // clock's time base). Real-time safe: no allocation, logging or locks;
  // blocks only in the clock. A pulse whose deadline has passed goes out at
  // once (and counts as late), so the position is never lost.
  MoveStats execute(const StepPlan& plan, std::int64_t start_ns, const std::atomic<bool>* stop = nullptr);

  // One pulse in `sense` at deadline_ns (absolute), or as soon as the lines
  // allow; counted late past late_threshold_ns. For callers that interleave
  // the pulses of several axes in time. Real-time safe; returns the lateness.
  std::int64_t step_at(std::int64_t deadline_ns, int sense);

  // Searches the home switch in homing_sense at the homing rate, after
  // backing off if it is already active; sets the position to
  // home_position_microsteps at its active edge. found=false without a
  // switch or when homing_max_rev passes without one.
  HomingResult home(const std::atomic<bool>* stop = nullptr);

  std::int64_t position_microsteps() const { return position_.load(std::memory_order_relaxed); }
  double angle_rad() const {
    return static_cast<double>(position_microsteps()) * settings_.mechanics.rad_per_microstep();
  }
  std::uint64_t late_pulses_total() const { return late_total_.load(std::memory_order_relaxed); }
  const StepperAxisSettings& settings() const { return settings_; }

 private:
  void set_sense(int sense);
  // One pulse at deadline_ns (or as soon as the lines allow); returns the
  // lateness against deadline_ns.
  std::int64_t pulse(std::int64_t deadline_ns, int sense);

  StepperAxisSettings settings_;
  StepLines& lines_;
  StepClock& clock_;
  int sense_ = 0;  // 0 until the dir line has been driven
  std::int64_t earliest_next_edge_ns_ = INT64_MIN;
  std::atomic<std::int64_t> position_{0};
  std::atomic<std::uint64_t> late_total_{0};
};

}  // namespace rotahrs::motor
