// The daemon's state as the outputs carry it (daemon/snapshot_sink.hpp): the
// state/mode/flag table of docs/daemon.md "Outputs", units, the table
// activity words, and the saturation flag's hold. Pure functions, no threads.
#include <gtest/gtest.h>

#include <cmath>

#include "daemon/snapshot_sink.hpp"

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

}  // namespace
}  // namespace rotahrs::daemon
