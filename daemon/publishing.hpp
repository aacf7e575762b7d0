#pragma once
// Housekeeping's publishing job: the estimator's records from the output ring
// to the OutputSinks (with the latest status), the status to every sink once
// per period and on every state change, and the error against the
// simulator's truth where there is one.
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/rings.hpp"
#include "daemon/rt.hpp"

namespace rotahrs::daemon {

// Against the simulator's truth while navigating with rotation (pitch, roll,
// heading; the heading only while known), deg.
struct TruthError {
  double max_deg[3] = {0, 0, 0};
  double final_deg[3] = {0, 0, 0};
};

class Publisher {
 public:
  // truth: nullptr without a simulator. The sink lists are read at each call.
  // records_due_ns: where drain() leaves the sinks' earliest due record time
  // (OutputSink::next_record_due_ns) for the estimator, which wakes
  // housekeeping only for a record at or after it.
  Publisher(Ring<NavOutput>& outputs, const std::vector<std::unique_ptr<OutputSink>>& sinks,
            const std::vector<std::unique_ptr<RealtimeSink>>& realtime_sinks, const TruthSource* truth,
            TruthError& error, LatencyHistogram& latency, std::atomic<std::int64_t>& records_due_ns);

  // The records queued since the last call to the sinks (st.last follows
  // them), the IMU stamp -> sinks done of each one a sink was due for into
  // `latency` (the others wait for the period by design); then the sinks'
  // own counters into st and their next due time into records_due_ns.
  void drain(DaemonStatus& st, DaemonState state);
  void state_changed(const DaemonStatus& st);
  // Timed outputs, liveness and commands of the sinks, once per period.
  void tick(const DaemonStatus& st);

 private:
  void track_error(const NavOutput& out);
  std::int64_t next_record_due_ns() const;

  Ring<NavOutput>& outputs_;
  const std::vector<std::unique_ptr<OutputSink>>& sinks_;
  const std::vector<std::unique_ptr<RealtimeSink>>& realtime_sinks_;
  const TruthSource* truth_;
  TruthError& error_;
  LatencyHistogram& latency_;
  std::atomic<std::int64_t>& records_due_ns_;
};

}  // namespace rotahrs::daemon
