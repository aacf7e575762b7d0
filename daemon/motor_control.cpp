#include "daemon/motor_control.hpp"

#include <algorithm>
#include <cmath>

namespace rotahrs::daemon {
namespace {

constexpr double kSwitchLead_s = 0.001;  // see SimTable: readers never saw the old plan past this
const TableAngles kHome{};

double angle_error_deg(const TableAngles& a, const TableAngles& b) {
  return std::max(std::abs(std::remainder(a.outer_z_rad - b.outer_z_rad, 2 * kPi)),
                  std::abs(std::remainder(a.inner_y_rad - b.inner_y_rad, 2 * kPi))) *
         kRadToDeg;
}

}  // namespace

MotorController::MotorController(const MotorSettings& settings, double encoder_delay_s, const motor::Sequencer& seq,
                                 TableDriver& driver, Ring<EncoderSample>& encoders, Ring<Event>& events,
                                 std::int64_t t0_ns)
    : s_(settings),
      encoder_delay_s_(encoder_delay_s),
      seq_(seq),
      driver_(driver),
      encoders_(encoders),
      events_(events),
      t0_ns_(t0_ns) {
  driver_.plan_changed(plan_);
}

void MotorController::switch_to(const TablePlan& after, double switch_s) {
  plan_ = {plan_.plan_at(switch_s), after, switch_s};
  driver_.plan_changed(plan_);
}

void MotorController::set_mode(Mode m, std::int64_t t_ns, const char* what, double a, double b) {
  mode_.store(m, std::memory_order_relaxed);
  events_.push(Event{t_ns, m == Mode::kStalled ? Event::Level::kWarn : Event::Level::kInfo, what, a, b});
}

void MotorController::move_home(double t, const TableAngles& from, Mode then, std::int64_t t_ns) {
  // Home is zero on both gimbals in the unwound sense: the scheme keeps each
  // within +-180 deg, so going straight to zero is the short way and unwinds the cables.
  const double start = t + kSwitchLead_s;
  switch_to(move_plan(from, kHome, start, s_.home_rate_deg_s * kDegToRad), start);
  set_mode(then, t_ns, then == Mode::kParking ? "table parking: homing" : "table homing to resume the scheme",
           from.outer_z_rad * kRadToDeg, from.inner_y_rad * kRadToDeg);
}

bool MotorController::move_done(double t) const {
  const TablePlan& p = plan_.after;
  return t >= p.t0_s + p.duration_s;
}

void MotorController::tick(std::int64_t t_ns) {
  const double t = t_s(t_ns);
  const Mode m = mode();

  // Requests from housekeeping.
  if (park_requested_.load(std::memory_order_relaxed) && !parking_) {
    parking_ = true;
    if (m != Mode::kStalled) move_home(t, plan_.at(seq_, t + kSwitchLead_s).angles, Mode::kParking, t_ns);
  } else if (run_requested_.load(std::memory_order_relaxed) && m == Mode::kHold && !parking_) {
    const double start = t + kSwitchLead_s;
    switch_to({TablePlan::Kind::kScheme, start, kHome, kHome, 0.0}, start);
    set_mode(Mode::kScheme, t_ns, "rotary scheme running");
  }

  // Command and read back.
  driver_.command(plan_.at(seq_, t), t_ns);
  EncoderSample e;
  if (!driver_.read_encoders(e)) return;
  encoders_.push(e);
  measured_ = e.angles;

  // Stall: the encoders stay off the command (at their own latch time) too long.
  const Mode now = mode();
  const bool moving_mode = now == Mode::kScheme || now == Mode::kRecovering || now == Mode::kParking;
  const double err_deg = angle_error_deg(e.angles, plan_.at(seq_, t_s(e.t_ns) - encoder_delay_s_).angles);
  if (moving_mode && err_deg > s_.stall_threshold_deg) {
    if (off_since_s_ < 0.0) off_since_s_ = t;
    if (t - off_since_s_ >= s_.stall_time_s) {
      const double start = t + kSwitchLead_s;
      switch_to({TablePlan::Kind::kHold, start, e.angles, e.angles, 0.0}, start);
      stalls_.fetch_add(1, std::memory_order_relaxed);
      stalled_at_s_ = t;
      off_since_s_ = -1.0;
      set_mode(Mode::kStalled, t_ns, "table stall: encoders not following (deg off, s)", err_deg, s_.stall_time_s);
    }
    return;
  }
  off_since_s_ = -1.0;

  switch (now) {
    case Mode::kStalled:
      if (t - stalled_at_s_ >= s_.stall_retry_s) move_home(t, measured_, parking_ ? Mode::kParking : Mode::kRecovering, t_ns);
      break;
    case Mode::kRecovering:
      if (move_done(t) && angle_error_deg(measured_, kHome) <= s_.home_tolerance_deg) {
        const double start = t + kSwitchLead_s;
        switch_to({TablePlan::Kind::kScheme, start, kHome, kHome, 0.0}, start);
        set_mode(Mode::kScheme, t_ns, "table following again: rotary scheme restarted");
      }
      break;
    case Mode::kParking:
      if (move_done(t) && angle_error_deg(measured_, kHome) <= s_.home_tolerance_deg)
        set_mode(Mode::kParked, t_ns, "table parked at home (encoders, deg)", measured_.outer_z_rad * kRadToDeg,
                 measured_.inner_y_rad * kRadToDeg);
      break;
    case Mode::kHold:
    case Mode::kScheme:
    case Mode::kParked:
      break;
  }
}

}  // namespace rotahrs::daemon
