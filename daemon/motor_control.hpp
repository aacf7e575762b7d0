#pragma once
// The motor thread's logic, one call per motor period: run the rotary scheme,
// detect a stall (encoders not following the command), stop and recover
// through home, park on request. Commands arrive and status leaves through
// atomics; events through a ring. No allocation, no logging, no blocking.
#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "daemon/rings.hpp"
#include "daemon/table_plan.hpp"
#include "motor/moves.hpp"

namespace rotahrs::daemon {

class MotorController {
 public:
  enum class Mode : int { kHold, kScheme, kStalled, kRecovering, kParking, kParked, kCalibrating };

  MotorController(const MotorSettings& settings, double encoder_delay_s, const motor::Sequencer& seq,
                  TableDriver& driver, Ring<EncoderSample>& encoders, Ring<Event>& events, std::int64_t t0_ns);

  void tick(std::int64_t t_ns);

  // From the housekeeping thread.
  void request_run() { run_requested_.store(true, std::memory_order_relaxed); }
  void request_park() { park_requested_.store(true, std::memory_order_relaxed); }
  // Park command: home and hold while true (resumable, unlike the stop's park);
  // false again restarts the scheme from home.
  void request_hold(bool hold) { hold_requested_.store(hold, std::memory_order_relaxed); }
  // Installation calibration: home, then the procedure set by set_calibration, then the scheme.
  void request_calibration() { calibration_requested_.store(true, std::memory_order_relaxed); }
  // Before the threads start: the table procedure (plan time from its start at home).
  void set_calibration(const motor::CalibrationPlan& plan, double settle_s);

  // To the other threads.
  Mode mode() const { return mode_.load(std::memory_order_relaxed); }
  bool rotation_active() const { return mode() == Mode::kScheme; }
  // Stopped by a fault (stall, recovery through home): the degraded mode.
  bool rotation_stopped() const { return mode() == Mode::kStalled || mode() == Mode::kRecovering; }
  bool stalled() const { return mode() == Mode::kStalled; }
  bool parked() const { return mode() == Mode::kParked; }
  std::uint64_t stalls() const { return stalls_.load(std::memory_order_relaxed); }
  bool calibrating() const { return mode() == Mode::kCalibrating; }
  // Daemon time (s) at which the calibration plan started at home; -1 while none runs.
  double calibration_start_s() const { return calibration_start_s_.load(std::memory_order_relaxed); }
  // 0..1 through the calibration procedure.
  double calibration_progress() const { return calibration_progress_.load(std::memory_order_relaxed); }
  // What the latest tick commanded; lock-free, for any thread.
  TableActivity activity() const;
  // The commanded segment in force at t_ns (the plan as last switched), for
  // the estimator thread; lock-free.
  TableSegment commanded_segment(std::int64_t t_ns) const;

 private:
  double t_s(std::int64_t t_ns) const { return static_cast<double>(t_ns - t0_ns_) * 1e-9; }
  void switch_to(const TablePlan& after, double switch_s);
  void set_mode(Mode m, std::int64_t t_ns, const char* what, double a = 0.0, double b = 0.0);
  void publish_activity(double t, const motor::GimbalState& commanded);
  // from: where the move starts (a stall: the encoders); default the plan's angles at rest.
  void move_home(double t, Mode then, std::int64_t t_ns, std::optional<TableAngles> from = std::nullopt);
  void start_scheme(double t, std::int64_t t_ns, const char* what);
  void calibration_tick(double t, std::int64_t t_ns);
  bool move_done(double t) const;

  MotorSettings s_;
  double encoder_delay_s_;
  const motor::Sequencer& seq_;
  TableDriver& driver_;
  Ring<EncoderSample>& encoders_;
  Ring<Event>& events_;
  std::int64_t t0_ns_;

  PlanPair plan_;
  SharedPlan commanded_;  // plan_, for the other threads
  std::atomic<Mode> mode_{Mode::kHold};
  std::atomic<bool> run_requested_{false}, park_requested_{false}, hold_requested_{false},
      calibration_requested_{false};
  std::atomic<double> calibration_start_s_{-1.0}, calibration_progress_{0.0};
  // The calibration procedure as plan segments, times from its start (built before the threads run).
  std::vector<TablePlan> calibration_segments_;
  double calibration_duration_s_ = 0.0;
  int calibration_segment_ = -1;  // -1: homing before the procedure
  std::atomic<std::uint64_t> stalls_{0};
  // TableActivity in one word, so a reader never mixes two ticks: kind (bits 0-1),
  // step index (2-15), phase x 65535 (16-31), cycles (32-63).
  std::atomic<std::uint64_t> activity_word_{0};
  double off_since_s_ = -1.0;  // encoder off the command since, -1 = following
  double stalled_at_s_ = 0.0;
  bool parking_ = false;  // a stall while parking resumes parking
  TableAngles measured_;
};

}  // namespace rotahrs::daemon
