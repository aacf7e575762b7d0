#include "daemon/snapshot_sink.hpp"

#include <cmath>

#include "core/frames.hpp"
#include "daemon/rt.hpp"
#include "ipc/snapshot_enums.hpp"

namespace rotahrs::daemon {

namespace {

// The table of docs/daemon.md "Outputs". No default: a new DaemonState fails
// to compile here (-Wswitch, an error whatever the flags) until it has a
// published state.
#pragma GCC diagnostic push
#pragma GCC diagnostic error "-Wswitch"
constexpr rotahrs_state published_state(DaemonState state) {
  switch (state) {
    case DaemonState::kStarting:
      return ROTAHRS_STATE_STARTING;
    case DaemonState::kAligning:
      return ROTAHRS_STATE_ALIGNING;
    case DaemonState::kNavigating:
    case DaemonState::kDegradedRotationStopped:
      return ROTAHRS_STATE_RUNNING;  // attitude still valid, mode FIXED
    case DaemonState::kDegradedImuStale:
      return ROTAHRS_STATE_FAULT;
    case DaemonState::kParking:
    case DaemonState::kParked:
    case DaemonState::kStopped:
      return ROTAHRS_STATE_PARKED;
    case DaemonState::kCalibrating:
      return ROTAHRS_STATE_CALIBRATING;
  }
  return ROTAHRS_STATE_FAULT;  // a value no enumerator names: say so rather than guess
}
#pragma GCC diagnostic pop
// The same table once more, so that editing the switch alone fails the build:
// readers rely on it (docs/daemon.md), it is not an implementation detail.
static_assert(published_state(DaemonState::kStarting) == ROTAHRS_STATE_STARTING &&
                  published_state(DaemonState::kAligning) == ROTAHRS_STATE_ALIGNING &&
                  published_state(DaemonState::kNavigating) == ROTAHRS_STATE_RUNNING &&
                  published_state(DaemonState::kDegradedRotationStopped) == ROTAHRS_STATE_RUNNING &&
                  published_state(DaemonState::kDegradedImuStale) == ROTAHRS_STATE_FAULT &&
                  published_state(DaemonState::kParking) == ROTAHRS_STATE_PARKED &&
                  published_state(DaemonState::kParked) == ROTAHRS_STATE_PARKED &&
                  published_state(DaemonState::kStopped) == ROTAHRS_STATE_PARKED &&
                  published_state(DaemonState::kCalibrating) == ROTAHRS_STATE_CALIBRATING,
              "DaemonState -> rotahrs_state is the table of docs/daemon.md \"Outputs\"");

// The daemon's own enums cross into the snapshot by a cast: same enumerators, same values.
// clang-format off
#define ROTAHRS_CALIBRATION_PAIRS(X)                                                                \
  X(CalibrationState::kNone, ROTAHRS_CAL_NONE) X(CalibrationState::kRunning, ROTAHRS_CAL_RUNNING) \
  X(CalibrationState::kDone, ROTAHRS_CAL_DONE) X(CalibrationState::kFailed, ROTAHRS_CAL_FAILED)
#define ROTAHRS_TABLE_ACTIVITY_PAIRS(X)                                                                            \
  X(TableActivity::Kind::kHolding, ROTAHRS_TABLE_HOLDING) X(TableActivity::Kind::kScheme, ROTAHRS_TABLE_SCHEME) \
  X(TableActivity::Kind::kMoving, ROTAHRS_TABLE_MOVING)
#define ROTAHRS_SOURCE_PAIRS(X) \
  X(DataSource::kSim, ROTAHRS_SOURCE_SIM) X(DataSource::kHardware, ROTAHRS_SOURCE_HARDWARE) \
  X(DataSource::kReplay, ROTAHRS_SOURCE_REPLAY)
// clang-format on
ROTAHRS_ASSERT_TWINS(CalibrationState, rotahrs_calibration_state, ROTAHRS_CALIBRATION_PAIRS)
ROTAHRS_ASSERT_TWINS(TableActivity::Kind, rotahrs_table_activity, ROTAHRS_TABLE_ACTIVITY_PAIRS)
ROTAHRS_ASSERT_TWINS(DataSource, rotahrs_source, ROTAHRS_SOURCE_PAIRS)

}  // namespace

rotahrs_state to_rotahrs_state(DaemonState state) { return published_state(state); }

SnapshotStatus snapshot_status(const DaemonStatus& st) {
  SnapshotStatus s;
  s.source = static_cast<std::uint64_t>(st.source);  // twins, checked above
  s.state = to_rotahrs_state(st.state);
  // The table's operation: the scheme (AHWR) unless a fault stopped it (AHNR).
  // A park or a calibration is a pause of the rotating operation, not a change of it.
  s.mode = st.state == DaemonState::kDegradedRotationStopped ? ROTAHRS_MODE_FIXED : ROTAHRS_MODE_ROTATING;
  s.calibration_state = static_cast<std::uint64_t>(st.calibration);  // twins, checked above
  std::uint64_t f = 0;
  if (st.flags.heading_set) f |= ROTAHRS_FLAG_HEADING_SET;
  if (st.flags.imu_stale) f |= ROTAHRS_FLAG_IMU_TIMEOUT;
  if (st.flags.stall || st.flags.rotation_stopped) f |= ROTAHRS_FLAG_TABLE_FAULT;
  s.status_flags = f;
  s.imu_ring_overflows = st.counters.imu_ring_overflows;
  s.encoder_samples = st.counters.encoder_samples;
  s.commands_accepted = st.counters.commands_accepted;
  s.commands_rejected = st.counters.commands_rejected;
  s.calibration_progress = st.calibration_progress;
  s.dds_written = st.counters.dds_written;
  return s;
}

bool SaturationLatch::update(const NavOutput& out) {
  if (out.counters.rejected_saturated != seen_) {
    seen_ = out.counters.rejected_saturated;
    last_saturated_ns_ = out.t_ns;
  }
  return last_saturated_ns_ >= 0 && out.t_ns - last_saturated_ns_ <= kHoldNs;
}

ipc::Snapshot make_snapshot(const NavOutput& out, std::uint64_t output_count, const SnapshotStatus& st) {
  ipc::Snapshot s{};
  s.t_ns = out.t_ns;
  s.output_count = output_count;
  for (std::size_t i = 0; i < 4; ++i) s.q_d_n[i] = out.q_d_n[i];
  s.pitch_rad = out.pitch_deg * kDegToRad;
  s.roll_rad = out.roll_deg * kDegToRad;
  s.heading_rad = out.heading_deg * kDegToRad;
  for (std::size_t i = 0; i < 3; ++i) {
    s.w_nd_d_rad_s[i] = out.w_nd_d_rad_s[i];
    s.accel_d_m_s2[i] = out.f_d_m_s2[i];
  }
  s.sigma_pitch_rad = out.sigma_deg[0] * kDegToRad;
  s.sigma_roll_rad = out.sigma_deg[1] * kDegToRad;
  // Without a heading reference the heading is relative to an arbitrary start:
  // published as 180 deg 1-sigma whatever the estimator's figure, so that the
  // flag and the covariance can never disagree.
  s.sigma_heading_rad = out.flags.heading_known ? out.sigma_deg[2] * kDegToRad : M_PI;
  s.table_az_rad = out.table.outer_z_rad;
  s.table_ay_rad = out.table.inner_y_rad;
  s.state = st.state;
  s.mode = st.mode;
  s.calibration_state = st.calibration_state;
  s.status_flags = st.status_flags | (out.flags.aligned ? ROTAHRS_FLAG_ALIGNED : 0) |
                   (out.flags.encoder_extrapolated ? ROTAHRS_FLAG_ENCODER_TIMEOUT : 0) |
                   (out.flags.heading_known ? 0 : ROTAHRS_FLAG_HEADING_UNKNOWN) |
                   (out.flags.gyro_cal_valid ? ROTAHRS_FLAG_GYRO_CAL : 0) |
                   (out.flags.gyrocompassing ? ROTAHRS_FLAG_GYROCOMPASS : 0);
  s.imu_samples = out.counters.imu_accepted + out.counters.rejected();
  s.imu_dropped = out.counters.rejected() + st.imu_ring_overflows;
  s.encoder_samples = st.encoder_samples;
  s.commands_accepted = st.commands_accepted;
  s.commands_rejected = st.commands_rejected;
  s.table_activity = static_cast<std::uint64_t>(st.table.kind);  // twins, checked above
  s.scheme_step = st.table.step_index;
  s.scheme_steps = st.table.step_count;
  s.scheme_cycles = st.table.cycles;
  s.step_phase = st.table.step_phase;
  s.calibration_progress = st.calibration_progress;
  s.dds_attitude_samples = st.dds_written.attitude;
  s.dds_ros_imu_samples = st.dds_written.ros_imu;
  s.dds_status_samples = st.dds_written.status;
  s.dds_imu_raw_samples = st.dds_written.imu_raw;
  s.source = st.source;
  return s;
}

ipc::WriterOptions snapshot_writer_options(const OutputSettings& o) {
  ipc::WriterOptions w;
  w.name = o.shm_name;
  w.mode = static_cast<mode_t>(o.shm_mode);
  w.group = o.shm_group;
  return w;
}

SnapshotSink::SnapshotSink(const ipc::WriterOptions& options) : writer_(options) {}

void SnapshotSink::on_output(const NavOutput& out, const TableActivity& table) {
  status_.try_load(last_status_, kStatusReadAttempts);  // else last period's words, still true within 50 ms
  SnapshotStatus st = last_status_;
  if (saturation_.update(out)) st.status_flags |= ROTAHRS_FLAG_SENSOR_SATURATED;
  st.table = table;
  writer_.publish(make_snapshot(out, ++output_count_, st));
  last_publish_ns_.store(out.t_ns, std::memory_order_relaxed);
}

void SnapshotSink::on_tick(const DaemonStatus& status) {
  status_.store(snapshot_status(status));
  // Only the heartbeat word is shared with publish(), and it is one atomic store.
  const bool no_recent_record = monotonic_ns() - last_publish_ns_.load(std::memory_order_relaxed) > kHeartbeatAfterNs;
  if (no_recent_record) writer_.heartbeat();
}

}  // namespace rotahrs::daemon
