// The daemon's state as the outputs carry it (daemon/snapshot_sink.hpp): the
// state/mode/flag table of docs/daemon.md "Outputs", units, the table
// activity words, and the saturation flag's hold. Pure functions, no threads.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>

#include "daemon/diagnostics.hpp"
#include "daemon/snapshot_sink.hpp"
#include "ipc/dds.hpp"

namespace rotahrs::daemon {
namespace {

constexpr std::int64_t kMs = 1'000'000;

NavOutput record_at(std::int64_t t_ns, std::uint64_t saturated_so_far) {
  NavOutput out;
  out.t_ns = t_ns;
  out.counters.rejected_saturated = saturated_so_far;
  return out;
}

TEST(OutputMapping, StatesModesAndFlagsAreTheDocumentedTable) {
  struct Row {
    DaemonState state;
    rotahrs_state published;
    rotahrs_mode mode;
  };
  // docs/daemon.md, "Outputs": the table as written there.
  const Row rows[] = {{DaemonState::kStarting, ROTAHRS_STATE_STARTING, ROTAHRS_MODE_ROTATING},
                      {DaemonState::kAligning, ROTAHRS_STATE_ALIGNING, ROTAHRS_MODE_ROTATING},
                      {DaemonState::kNavigating, ROTAHRS_STATE_RUNNING, ROTAHRS_MODE_ROTATING},
                      {DaemonState::kDegradedRotationStopped, ROTAHRS_STATE_RUNNING, ROTAHRS_MODE_FIXED},
                      {DaemonState::kDegradedImuStale, ROTAHRS_STATE_FAULT, ROTAHRS_MODE_ROTATING},
                      {DaemonState::kParking, ROTAHRS_STATE_PARKED, ROTAHRS_MODE_ROTATING},
                      {DaemonState::kParked, ROTAHRS_STATE_PARKED, ROTAHRS_MODE_ROTATING},
                      {DaemonState::kStopped, ROTAHRS_STATE_PARKED, ROTAHRS_MODE_ROTATING},
                      {DaemonState::kCalibrating, ROTAHRS_STATE_CALIBRATING, ROTAHRS_MODE_ROTATING}};
  for (const Row& r : rows) {
    DaemonStatus st;
    st.state = r.state;
    const SnapshotStatus s = snapshot_status(st);
    EXPECT_EQ(s.state, std::uint64_t{r.published}) << to_string(r.state);
    EXPECT_EQ(s.mode, std::uint64_t{r.mode}) << to_string(r.state);
  }
  DaemonStatus st;
  st.flags.stall = true;
  st.flags.imu_stale = true;
  st.flags.heading_set = true;
  EXPECT_EQ(snapshot_status(st).status_flags,
            ROTAHRS_FLAG_TABLE_FAULT | ROTAHRS_FLAG_IMU_TIMEOUT | ROTAHRS_FLAG_HEADING_SET);
}

// Issue 14: hardware only when both backends are; any simulated one is the
// simulated rig; otherwise a record log is a replay. The table written out.
TEST(OutputMapping, TheSourceIsHardwareOnlyWithBothBackendsReal) {
  struct Row {
    ImuBackend imu;
    MotorBackend motor;
    rotahrs_source source;
    rotahrs_dds_DataSource dds;
  };
  const Row rows[] = {{ImuBackend::kSim, MotorBackend::kSim, ROTAHRS_SOURCE_SIM, rotahrs_dds_SOURCE_SIM},
                      {ImuBackend::kSim, MotorBackend::kGpiod, ROTAHRS_SOURCE_SIM, rotahrs_dds_SOURCE_SIM},
                      {ImuBackend::kIio, MotorBackend::kSim, ROTAHRS_SOURCE_SIM, rotahrs_dds_SOURCE_SIM},
                      {ImuBackend::kReplay, MotorBackend::kSim, ROTAHRS_SOURCE_SIM, rotahrs_dds_SOURCE_SIM},
                      {ImuBackend::kIio, MotorBackend::kGpiod, ROTAHRS_SOURCE_HARDWARE, rotahrs_dds_SOURCE_HARDWARE},
                      {ImuBackend::kReplay, MotorBackend::kReplay, ROTAHRS_SOURCE_REPLAY, rotahrs_dds_SOURCE_REPLAY},
                      {ImuBackend::kIio, MotorBackend::kReplay, ROTAHRS_SOURCE_REPLAY, rotahrs_dds_SOURCE_REPLAY},
                      {ImuBackend::kReplay, MotorBackend::kGpiod, ROTAHRS_SOURCE_REPLAY, rotahrs_dds_SOURCE_REPLAY}};
  for (const Row& r : rows) {
    DaemonConfig cfg;
    cfg.imu.backend = r.imu;
    cfg.motor.backend = r.motor;
    DaemonStatus st;
    st.source = data_source(cfg);
    const ipc::Snapshot s = make_snapshot(NavOutput{}, 1, snapshot_status(st));
    const std::string what = std::string(to_string(r.imu)).append(" + ").append(to_string(r.motor));
    EXPECT_EQ(s.source, std::uint64_t{r.source}) << what;
    EXPECT_EQ(ipc::to_dds_attitude(s).source, r.dds) << what;
    EXPECT_EQ(ipc::to_dds_status(s, 1, "").source, r.dds) << what;
  }
  EXPECT_EQ(SnapshotStatus{}.source, std::uint64_t{ROTAHRS_SOURCE_SIM}) << "before the first status: not hardware";
}

TEST(OutputMapping, SnapshotCarriesAnglesInRadiansAndTheTableActivity) {
  NavOutput out;
  out.pitch_deg = 90.0;
  out.heading_deg = 180.0;
  out.sigma_deg = {1.0, 2.0, 45.0};
  out.flags.aligned = true;
  SnapshotStatus st;
  st.table = {TableActivity::Kind::kScheme, 6, 16, 3, 0.25};
  st.calibration_progress = 0.5;
  st.dds_written.attitude = 10;
  st.dds_written.imu_raw = 4;
  const ipc::Snapshot s = make_snapshot(out, 9, st);
  EXPECT_DOUBLE_EQ(s.pitch_rad, M_PI / 2);
  EXPECT_DOUBLE_EQ(s.heading_rad, M_PI);
  EXPECT_DOUBLE_EQ(s.sigma_heading_rad, M_PI / 4);
  EXPECT_EQ(s.output_count, 9U);
  EXPECT_EQ(s.status_flags & ROTAHRS_FLAG_ALIGNED, ROTAHRS_FLAG_ALIGNED);
  EXPECT_EQ(s.table_activity, std::uint64_t{ROTAHRS_TABLE_SCHEME});
  EXPECT_EQ(s.scheme_step, 6U);
  EXPECT_EQ(s.scheme_steps, 16U);
  EXPECT_EQ(s.scheme_cycles, 3U);
  EXPECT_EQ(s.step_phase, 0.25);
  EXPECT_EQ(s.calibration_progress, 0.5);
  EXPECT_EQ(s.dds_attitude_samples, 10U);
  EXPECT_EQ(s.dds_imu_raw_samples, 4U);
}

// A navigating record with every word the heading tests look at.
NavOutput navigating_record(bool heading_known) {
  NavOutput out;
  out.flags.aligned = true;
  out.flags.heading_known = heading_known;
  out.sigma_deg = {0.5, 0.25, 2.0};
  return out;
}

TEST(OutputMapping, HeadingUnknownIsAFlagAnd180DegreesInEveryOutput) {
  const ipc::Snapshot s = make_snapshot(navigating_record(false), 1, SnapshotStatus{});
  EXPECT_EQ(s.status_flags & ROTAHRS_FLAG_HEADING_UNKNOWN, ROTAHRS_FLAG_HEADING_UNKNOWN);
  EXPECT_EQ(s.sigma_heading_rad, M_PI) << "180 deg, whatever the record's own figure (2 deg here)";
  EXPECT_DOUBLE_EQ(s.sigma_pitch_rad, 0.5 * M_PI / 180) << "pitch and roll keep theirs";

  const rotahrs_dds_Attitude a = ipc::to_dds_attitude(s);
  EXPECT_EQ(a.status_flags & ROTAHRS_FLAG_HEADING_UNKNOWN, ROTAHRS_FLAG_HEADING_UNKNOWN);
  EXPECT_EQ(a.sigma_heading_rad, M_PI);
  const rotahrs_dds_Status st = ipc::to_dds_status(s, 1, "");
  EXPECT_EQ(st.status_flags & ROTAHRS_FLAG_HEADING_UNKNOWN, ROTAHRS_FLAG_HEADING_UNKNOWN);

  // ROS: the yaw (about z up) variance is (180 deg)^2; roll and pitch stay small.
  const sensor_msgs_msg_dds__Imu_ imu = ipc::to_ros_imu(s, "base", 0);
  EXPECT_DOUBLE_EQ(imu.orientation_covariance[8], M_PI * M_PI);
  EXPECT_DOUBLE_EQ(imu.orientation_covariance[0], std::pow(0.25 * M_PI / 180, 2)) << "roll";
  EXPECT_DOUBLE_EQ(imu.orientation_covariance[4], std::pow(0.5 * M_PI / 180, 2)) << "pitch";
}

TEST(OutputMapping, AKnownHeadingKeepsTheRecordsSigmaAndNoFlag) {
  const ipc::Snapshot s = make_snapshot(navigating_record(true), 1, SnapshotStatus{});
  EXPECT_EQ(s.status_flags & ROTAHRS_FLAG_HEADING_UNKNOWN, 0U);
  EXPECT_DOUBLE_EQ(s.sigma_heading_rad, 2.0 * M_PI / 180);
  EXPECT_DOUBLE_EQ(ipc::to_ros_imu(s, "base", 0).orientation_covariance[8], std::pow(2.0 * M_PI / 180, 2));
}

TEST(OutputMapping, GyroCalibrationAndGyrocompassingAreTheirFlags) {
  NavOutput out = navigating_record(true);
  EXPECT_EQ(make_snapshot(out, 1, SnapshotStatus{}).status_flags & ROTAHRS_FLAG_GYRO_CAL, 0U);
  out.flags.gyro_cal_valid = true;
  EXPECT_EQ(make_snapshot(out, 2, SnapshotStatus{}).status_flags & ROTAHRS_FLAG_GYRO_CAL, ROTAHRS_FLAG_GYRO_CAL);
  EXPECT_EQ(make_snapshot(out, 3, SnapshotStatus{}).status_flags & ROTAHRS_FLAG_GYROCOMPASS, 0U);
  out.flags.gyrocompassing = true;
  EXPECT_EQ(make_snapshot(out, 4, SnapshotStatus{}).status_flags & ROTAHRS_FLAG_GYROCOMPASS, ROTAHRS_FLAG_GYROCOMPASS);
}

TEST(OutputMapping, TheRateWordIsTheVehicleRateWithEarthRateRemoved) {
  NavOutput out;
  out.w_nd_d_rad_s = {0.1, -0.2, 0.3};
  out.gyro_b_rad_s = {9.0, 9.0, 9.0};  // the raw gyro, in IMU axes: must not leak in
  const ipc::Snapshot s = make_snapshot(out, 1, SnapshotStatus{});
  EXPECT_EQ(s.w_nd_d_rad_s[0], 0.1);
  EXPECT_EQ(s.w_nd_d_rad_s[1], -0.2);
  EXPECT_EQ(s.w_nd_d_rad_s[2], 0.3);
  EXPECT_EQ(ipc::to_dds_attitude(s).w_nd_d_rad_s[2], 0.3);
}

TEST(OutputMapping, OneSaturatedSampleHoldsTheFlagForOneSecondOfSampleTime) {
  SaturationLatch latch;
  EXPECT_FALSE(latch.update(record_at(0, 0)));
  EXPECT_FALSE(latch.update(record_at(5 * kMs, 0)));
  EXPECT_TRUE(latch.update(record_at(10 * kMs, 1))) << "the record after the rejected sample";
  EXPECT_TRUE(latch.update(record_at(500 * kMs, 1)));
  EXPECT_TRUE(latch.update(record_at(1010 * kMs, 1))) << "exactly the hold";
  EXPECT_FALSE(latch.update(record_at(1015 * kMs, 1))) << "past the hold";
  EXPECT_TRUE(latch.update(record_at(2000 * kMs, 4))) << "more saturated samples: set again";
  EXPECT_FALSE(latch.update(record_at(3001 * kMs, 4)));
}

// A hardware failure is named in the diagnostics before the symptom it
// causes (a stale IMU, a stalled table), so an operator reads the cause.
TEST(OutputMapping, AVanishedImuAndFailedMotorLinesAreNamedBeforeTheirSymptoms) {
  DaemonStatus st;
  st.counters.imu_samples = 1000;
  st.flags.imu_stale = true;
  st.flags.stall = true;
  DiagnosticsBaseline none = diagnostics_baseline(st, 0);
  std::vector<ipc::DiagnosticStatus> d = make_diagnostics(st, none, 0);
  EXPECT_EQ(d[0].message, "no IMU sample within imu.stale_timeout_s");
  EXPECT_EQ(d[1].message, "stall: the encoders do not follow the command");
  st.flags.imu_vanished = true;
  st.flags.motor_line_error = ENODEV;
  st.counters.imu_reconnects = 2;
  d = make_diagnostics(st, none, 0);
  EXPECT_EQ(d[0].level, ipc::DiagnosticLevel::kError);
  EXPECT_EQ(d[0].message, "IMU device vanished (driver unbound or unplugged): set up again when it returns");
  EXPECT_EQ(d[1].level, ipc::DiagnosticLevel::kError);
  EXPECT_EQ(d[1].message, "motor lines failed (chip removed?): the table no longer follows its commands");
  bool reconnects = false;
  for (const auto& [k, v] : d[0].values) reconnects = reconnects || (k == "reconnects" && v == "2");
  EXPECT_TRUE(reconnects);
}

}  // namespace
}  // namespace rotahrs::daemon
