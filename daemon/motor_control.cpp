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
  commanded_.store(plan_);
}

void MotorController::switch_to(const TablePlan& after, double switch_s) {
  plan_ = plan_.then(after, switch_s);
  driver_.plan_changed(plan_);
  commanded_.store(plan_);
}

TableSegment MotorController::commanded_segment(std::int64_t t_ns) const {
  return daemon::commanded_segment(commanded_.load(), seq_, t_s(t_ns), t0_ns_);
}

void MotorController::set_mode(Mode m, std::int64_t t_ns, const char* what, double a, double b) {
  mode_.store(m, std::memory_order_relaxed);
  events_.push(Event{t_ns, m == Mode::kStalled ? Event::Level::kWarn : Event::Level::kInfo, what, a, b});
}

void MotorController::move_home(double t, Mode then, std::int64_t t_ns, std::optional<TableAngles> from) {
  // Never from mid-turn: a stepper cannot stop dead from 45 deg/s. The move
  // starts where the turn (or move) in progress ends, at rest, at most one
  // scheme step later; the raised cosine takes it home from there.
  const double start = rest_time_s(plan_.plan_at(t + kSwitchLead_s), seq_, t + kSwitchLead_s);
  const TableAngles at = from.value_or(plan_.at(seq_, start).angles);
  // Home is zero on both gimbals in the unwound sense: the scheme keeps each
  // within +-180 deg, so going straight to zero is the short way and unwinds the cables.
  switch_to(move_plan(at, kHome, start, s_.home_rate_deg_s * kDegToRad), start);
  set_mode(then, t_ns,
           then == Mode::kParking       ? "table parking: homing once at rest, from (deg)"
           : then == Mode::kCalibrating ? "calibration: table homing once at rest, from (deg)"
                                        : "table homing to resume the scheme, from (deg)",
           at.outer_z_rad * kRadToDeg, at.inner_y_rad * kRadToDeg);
}

void MotorController::start_scheme(double t, std::int64_t t_ns, const char* what) {
  const double start = t + kSwitchLead_s;
  switch_to({TablePlan::Kind::kScheme, start, kHome, kHome, 0.0}, start);
  set_mode(Mode::kScheme, t_ns, what);
}

void MotorController::set_calibration(const motor::CalibrationPlan& plan, double settle_s) {
  // The procedure as the plan kinds the motor thread and the simulated table
  // share: per direction a move, then a hold through settle and dwell; then home.
  calibration_segments_.clear();
  TableAngles at = kHome;
  double t = 0.0;
  for (const motor::DwellWindow& w : plan.windows) {
    const double move_end = w.start_s - settle_s;
    if (move_end > t) calibration_segments_.push_back({TablePlan::Kind::kMove, t, at, w.commanded, move_end - t});
    calibration_segments_.push_back({TablePlan::Kind::kHold, move_end, w.commanded, w.commanded, w.end_s - move_end});
    at = w.commanded;
    t = w.end_s;
  }
  if (plan.plan.duration_s() > t)
    calibration_segments_.push_back({TablePlan::Kind::kMove, t, at, kHome, plan.plan.duration_s() - t});
  calibration_duration_s_ = plan.plan.duration_s();
}

void MotorController::calibration_tick(double t, std::int64_t t_ns) {
  if (calibration_segment_ < 0) {  // homing first: the procedure starts at home
    if (!move_done(t) || angle_error_deg(measured_, kHome) > s_.home_tolerance_deg) return;
    const double start = t + kSwitchLead_s;
    calibration_segment_ = 0;
    calibration_progress_.store(0.0, std::memory_order_relaxed);
    calibration_start_s_.store(start, std::memory_order_relaxed);
    TablePlan first = calibration_segments_.front();
    first.t0_s += start;
    switch_to(first, start);
    events_.push(Event{t_ns, Event::Level::kInfo, "calibration: procedure started at home (s long)",
                       calibration_duration_s_, 0.0});
    return;
  }
  const double start = calibration_start_s_.load(std::memory_order_relaxed);
  calibration_progress_.store(std::clamp((t - start) / calibration_duration_s_, 0.0, 1.0), std::memory_order_relaxed);
  if (!move_done(t)) return;
  // Segments join without a jump (each starts where the last one holds), so
  // switching on the first tick after a segment's end changes no angle.
  if (++calibration_segment_ < static_cast<int>(calibration_segments_.size())) {
    TablePlan next = calibration_segments_[static_cast<std::size_t>(calibration_segment_)];
    next.t0_s += start;
    switch_to(next, next.t0_s);
    return;
  }
  calibration_start_s_.store(-1.0, std::memory_order_relaxed);
  calibration_progress_.store(1.0, std::memory_order_relaxed);
  start_scheme(t, t_ns, "calibration procedure done: rotary scheme restarted from home");
}

void MotorController::publish_activity(double t, const motor::GimbalState& commanded) {
  const TablePlan& plan = plan_.plan_at(t);
  TableActivity::Kind kind = TableActivity::Kind::kHolding;
  if (plan.kind == TablePlan::Kind::kScheme) kind = TableActivity::Kind::kScheme;
  if (plan.kind == TablePlan::Kind::kMove && commanded.step_phase < 1.0) kind = TableActivity::Kind::kMoving;
  const auto phase = static_cast<std::uint64_t>(std::lround(std::clamp(commanded.step_phase, 0.0, 1.0) * 65535.0));
  const std::uint64_t step = std::min<std::uint64_t>(commanded.step_index, 0x3FFF);
  const std::uint64_t cycles = std::min<std::uint64_t>(commanded.cycle, 0xFFFFFFFF);
  activity_word_.store(static_cast<std::uint64_t>(kind) | step << 2 | phase << 16 | cycles << 32,
                       std::memory_order_relaxed);
}

TableActivity MotorController::activity() const {
  const std::uint64_t w = activity_word_.load(std::memory_order_relaxed);
  TableActivity a;
  a.kind = static_cast<TableActivity::Kind>(w & 0x3);
  a.step_index = static_cast<std::uint32_t>((w >> 2) & 0x3FFF);
  a.step_phase = static_cast<double>((w >> 16) & 0xFFFF) / 65535.0;
  a.cycles = static_cast<std::uint32_t>(w >> 32);
  a.step_count = static_cast<std::uint32_t>(seq_.scheme().steps.size());
  return a;
}

bool MotorController::move_done(double t) const {
  const TablePlan& p = plan_.after;
  return t >= p.t0_s + p.duration_s;
}

void MotorController::tick(std::int64_t t_ns) {
  const double t = t_s(t_ns);
  const Mode m = mode();
  const bool hold = hold_requested_.load(std::memory_order_relaxed);  // park command in force

  // Requests from housekeeping.
  if (park_requested_.load(std::memory_order_relaxed) && !parking_) {
    parking_ = true;
    calibration_start_s_.store(-1.0, std::memory_order_relaxed);
    if (m != Mode::kStalled) move_home(t, Mode::kParking, t_ns);
  } else if (parking_) {
    // Stopping: nothing else is taken up.
  } else if (hold && (m == Mode::kScheme || m == Mode::kHold || m == Mode::kCalibrating)) {
    calibration_start_s_.store(-1.0, std::memory_order_relaxed);  // a park aborts a calibration
    move_home(t, Mode::kParking, t_ns);
  } else if (calibration_requested_.exchange(false, std::memory_order_relaxed) && !hold &&
             (m == Mode::kScheme || m == Mode::kHold || m == Mode::kParked)) {
    calibration_segment_ = -1;
    move_home(t, Mode::kCalibrating, t_ns);
  } else if (!hold && m == Mode::kParked) {
    start_scheme(t, t_ns, "park released: rotary scheme restarted from home");
  } else if (run_requested_.load(std::memory_order_relaxed) && m == Mode::kHold) {
    start_scheme(t, t_ns, "rotary scheme running");
  }

  // Command and read back.
  const motor::GimbalState commanded = plan_.at(seq_, t);
  driver_.command(commanded, t_ns);
  publish_activity(t, commanded);
  EncoderSample e;
  if (!driver_.read_encoders(e)) return;
  encoders_.push(e);
  measured_ = e.angles;

  // Stall: the encoders stay off the command (at their own latch time) too long.
  const Mode now = mode();
  const bool moving_mode =
      now == Mode::kScheme || now == Mode::kRecovering || now == Mode::kParking || now == Mode::kCalibrating;
  const double err_deg = angle_error_deg(e.angles, plan_.at(seq_, t_s(e.t_ns) - encoder_delay_s_).angles);
  if (moving_mode && err_deg > s_.stall_threshold_deg) {
    if (off_since_s_ < 0.0) off_since_s_ = t;
    if (t - off_since_s_ >= s_.stall_time_s) {
      const double start = t + kSwitchLead_s;
      switch_to({TablePlan::Kind::kHold, start, e.angles, e.angles, 0.0}, start);
      stalls_.fetch_add(1, std::memory_order_relaxed);
      stalled_at_s_ = t;
      off_since_s_ = -1.0;
      calibration_start_s_.store(-1.0, std::memory_order_relaxed);  // a stall aborts a calibration
      set_mode(Mode::kStalled, t_ns, "table stall: encoders not following (deg off, s)", err_deg, s_.stall_time_s);
    }
    return;
  }
  off_since_s_ = -1.0;

  switch (now) {
    case Mode::kStalled:
      if (t - stalled_at_s_ >= s_.stall_retry_s)
        move_home(t, parking_ || hold ? Mode::kParking : Mode::kRecovering, t_ns, measured_);  // from where it stopped
      break;
    case Mode::kRecovering:
      if (move_done(t) && angle_error_deg(measured_, kHome) <= s_.home_tolerance_deg)
        start_scheme(t, t_ns, "table following again: rotary scheme restarted");
      break;
    case Mode::kCalibrating:
      calibration_tick(t, t_ns);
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
