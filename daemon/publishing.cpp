#include "daemon/publishing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rotahrs::daemon {

Publisher::Publisher(Ring<NavOutput>& outputs, const std::vector<std::unique_ptr<OutputSink>>& sinks,
                     const std::vector<std::unique_ptr<RealtimeSink>>& realtime_sinks, const TruthSource* truth,
                     TruthError& error, LatencyHistogram& latency, std::atomic<std::int64_t>& records_due_ns)
    : outputs_(outputs),
      sinks_(sinks),
      realtime_sinks_(realtime_sinks),
      truth_(truth),
      error_(error),
      latency_(latency),
      records_due_ns_(records_due_ns) {}

std::int64_t Publisher::next_record_due_ns() const {
  std::int64_t due = std::numeric_limits<std::int64_t>::max();  // no sink: no record wakes housekeeping
  for (const auto& sink : sinks_) due = std::min(due, sink->next_record_due_ns());
  return due;
}

void Publisher::track_error(const NavOutput& out) {
  const Attitude t = truth_->vehicle_attitude(out.t_ns);
  const double e[3] = {out.pitch_deg - t.pitch_deg, out.roll_deg - t.roll_deg,
                       wrap_deg_180(out.heading_deg - t.heading_deg)};
  // An unknown heading (no reference yet) is a placeholder, not an estimate.
  const int angles = out.flags.heading_known ? 3 : 2;
  for (int i = 0; i < angles; ++i) {
    error_.final_deg[i] = e[i];
    error_.max_deg[i] = std::max(error_.max_deg[i], std::abs(e[i]));
  }
}

void Publisher::drain(DaemonStatus& st, DaemonState state) {
  for (NavOutput out; outputs_.pop(out);) {
    st.last = out;
    // Only while the daemon navigates with rotation: parking and calibration
    // moves are one way and leave an uncancelled error by design.
    const bool navigating_with_rotation = state == DaemonState::kNavigating && out.state == NavState::kNavigating;
    if (navigating_with_rotation && truth_ != nullptr) track_error(out);
    const bool due = out.t_ns >= next_record_due_ns();  // before the sinks move it on
    for (const auto& sink : sinks_) sink->on_output(out, st);
    if (due) latency_.add(monotonic_ns() - out.t_ns);
  }
  for (const auto& sink : sinks_) sink->add_counters(st.counters);
  records_due_ns_.store(next_record_due_ns(), std::memory_order_relaxed);
}

void Publisher::state_changed(const DaemonStatus& st) {
  for (const auto& sink : sinks_) sink->on_state(st);
}

void Publisher::tick(const DaemonStatus& st) {
  for (const auto& sink : realtime_sinks_) sink->on_tick(st);
  for (const auto& sink : sinks_) sink->on_tick(st);
}

}  // namespace rotahrs::daemon
