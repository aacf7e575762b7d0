#pragma once
// The daemon's lifecycle (docs/daemon.md "Lifecycle"): a pure state
// function of what the threads report, and the housekeeping's state machine
// around it, which adds the stop request and the parking bound.
#include <cstdint>
#include <optional>

#include "daemon/backends.hpp"

namespace rotahrs::daemon {

struct Transition {
  double t_s = 0.0;
  DaemonState from, to;
};

struct LifecycleInputs {
  NavState nav = NavState::kWaiting;
  bool imu_stale = false, rotation_stopped = false, stop_requested = false, parked = false, park_timed_out = false;
  bool park_commanded = false;  // a park command holds the table (until resume)
  bool calibrating = false;     // the calibration procedure runs or its result is pending
};

// Precedence: stop > IMU stale > park command > calibrating > aligning > rotation stopped > navigating.
DaemonState next_state(DaemonState current, const LifecycleInputs& in);

class Lifecycle {
 public:
  // Parking for a stop gets shutdown_bound_s - 1 s.
  explicit Lifecycle(double shutdown_bound_s);

  DaemonState state() const { return state_; }
  // The first call marks the stop (now_ns) and returns true: the caller
  // parks the table. Later calls return false.
  bool begin_stop(std::int64_t now_ns);
  bool stopping() const { return stop_at_ns_ >= 0; }
  // One period: in.stop_requested and in.park_timed_out come from the stop;
  // the transition when the state changed (logged here).
  std::optional<Transition> update(LifecycleInputs in, std::int64_t now_ns, double uptime_s);

 private:
  DaemonState state_ = DaemonState::kStarting;
  std::int64_t stop_at_ns_ = -1;
  std::int64_t park_bound_ns_;
};

}  // namespace rotahrs::daemon
