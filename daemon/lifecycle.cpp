#include "daemon/lifecycle.hpp"

#include <spdlog/spdlog.h>

namespace rotahrs::daemon {

const char* to_string(DaemonState s) {
  switch (s) {
    case DaemonState::kStarting:
      return "starting";
    case DaemonState::kAligning:
      return "aligning";
    case DaemonState::kNavigating:
      return "navigating";
    case DaemonState::kDegradedRotationStopped:
      return "degraded-rotation-stopped";
    case DaemonState::kDegradedImuStale:
      return "degraded-imu-stale";
    case DaemonState::kParking:
      return "parking";
    case DaemonState::kParked:
      return "parked";
    case DaemonState::kCalibrating:
      return "calibrating";
    case DaemonState::kStopped:
      return "stopped";
  }
  return "?";
}

DaemonState next_state(DaemonState current, const LifecycleInputs& in) {
  if (current == DaemonState::kStopped) return current;
  if (in.stop_requested) return in.parked || in.park_timed_out ? DaemonState::kStopped : DaemonState::kParking;
  const bool had_imu = current != DaemonState::kStarting;
  if (in.imu_stale && had_imu) return DaemonState::kDegradedImuStale;
  if (in.park_commanded) return in.parked ? DaemonState::kParked : DaemonState::kParking;
  if (in.calibrating) return DaemonState::kCalibrating;
  if (in.nav == NavState::kWaiting) return DaemonState::kStarting;
  if (in.nav == NavState::kAligning) return DaemonState::kAligning;
  if (in.rotation_stopped) return DaemonState::kDegradedRotationStopped;
  return DaemonState::kNavigating;
}

Lifecycle::Lifecycle(double shutdown_bound_s)
    : park_bound_ns_(static_cast<std::int64_t>((shutdown_bound_s - 1.0) * 1e9)) {}

bool Lifecycle::begin_stop(std::int64_t now_ns) {
  if (stop_at_ns_ >= 0) return false;
  stop_at_ns_ = now_ns;
  return true;
}

std::optional<Transition> Lifecycle::update(LifecycleInputs in, std::int64_t now_ns, double uptime_s) {
  in.stop_requested = stopping();
  in.park_timed_out = stopping() && now_ns - stop_at_ns_ > park_bound_ns_;
  const DaemonState next = next_state(state_, in);
  if (next == state_) return std::nullopt;
  spdlog::info("state: {} -> {}", to_string(state_), to_string(next));
  const Transition t{uptime_s, state_, next};
  state_ = next;
  return t;
}

}  // namespace rotahrs::daemon
