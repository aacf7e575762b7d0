// The daemon in-process on the simulated rig, with injected faults: each
// ends in its documented degraded state and recovers, and the attitude stays
// right against the simulator's truth (the configured vehicle attitude).
// Also the configuration's effect on a run: no heading reference
// (heading_source = "none") and a rotary scheme from motor.scheme.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "record/log_writer.hpp"
#include "record/replay.hpp"
#include "tests/daemon/daemon_test_config.hpp"
#include "tests/daemon/daemon_wait.hpp"
#include "tests/support/scratch_dir.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

namespace {

constexpr double kTruthPitch = 2.0, kTruthRoll = -1.0, kTruthHeading = 30.0;  // the [sim] defaults
constexpr auto kMaxWait = std::chrono::seconds(40);                           // bounds each test's run time

std::string temp_dir(const char* name) {
  return rotahrs::testing::scratch_dir(std::string("rotahrsd-test-") + name).string();
}

// Runs until `done` holds for the status and transitions (or the bound), then stops; returns the exit code.
template <typename Done>
int run_until(Daemon& d, Done done) {
  EXPECT_EQ(d.start(), "");
  const auto until = std::chrono::steady_clock::now() + kMaxWait;
  while (!done(d.status(), d.transitions()) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  d.request_stop("test");
  return d.join();
}

// The short test config with more keys in one of its sections ("[motor]", "[estimator]").
std::string with_keys(std::string config, const std::string& section, const std::string& keys) {
  const std::size_t at = config.find(section + "\n");
  config.insert(at + section.size() + 1, keys);
  return config;
}

// The daemon's record log under `dir` (record_keys), so that a test judges
// every estimate of the run, not only the last one.
std::string record_keys(const std::string& dir) { return "[record]\nenabled = true\nprefix = \"" + dir + "/run\"\n"; }

// The largest error against the simulator's truth over every record the
// daemon logged while navigating (heading only where it is known), from its
// record log. A record whose table angles the estimator extrapolated or did
// not have (the motor thread ran late on a loaded machine) says so and is
// held to its 3-sigma instead.
struct RunErrors {
  std::uint64_t judged = 0, flagged = 0, heading_judged = 0;
  double peak_deg[3] = {0.0, 0.0, 0.0};  // pitch, roll, heading
  double worst_flagged_ratio = 0.0;      // |error| / sigma
};

RunErrors errors_over_every_record(const std::string& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string p = e.path().string();
    const std::string first = ".000000.rlog";
    if (p.starts_with(dir + "/run-") && p.ends_with(first))
      files = record::log_files(p.substr(0, p.size() - first.size()));
  }
  RunErrors r;
  EXPECT_FALSE(files.empty()) << "no record log under " << dir;
  if (files.empty()) return r;
  record::LogReader reader(files);
  record::replay_log(reader, std::nullopt, [&](const NavOutput& replayed, const NavOutput* live) {
    const NavOutput& o = live ? *live : replayed;
    if (o.state != NavState::kNavigating) return;
    const double e[3] = {o.pitch_deg - kTruthPitch, o.roll_deg - kTruthRoll,
                         o.flags.heading_known ? wrap_deg_180(o.heading_deg - kTruthHeading) : 0.0};
    if (o.flags.encoder_extrapolated || o.flags.table_unknown) {
      ++r.flagged;
      for (int a = 0; a < 3; ++a)
        r.worst_flagged_ratio = std::max(r.worst_flagged_ratio, std::abs(e[a]) / o.sigma_deg[a]);
      return;
    }
    ++r.judged;
    if (o.flags.heading_known) ++r.heading_judged;
    for (int a = 0; a < 3; ++a) r.peak_deg[a] = std::max(r.peak_deg[a], std::abs(e[a]));
  });
  return r;
}

// Every navigating record within tol_deg of the truth (heading where known);
// prints the run's peaks, the figure the bound was set from.
void expect_every_record_near_truth(const std::string& dir, double tol_deg) {
  const RunErrors r = errors_over_every_record(dir);
  std::cout << "[ truth ] " << r.judged << " navigating records (" << r.heading_judged
            << " with heading): peak |error| " << r.peak_deg[0] << " / " << r.peak_deg[1] << " / " << r.peak_deg[2]
            << " deg (pitch / roll / heading); " << r.flagged << " flagged, worst |error| / sigma "
            << r.worst_flagged_ratio << "\n";
  EXPECT_GT(r.judged, 200u) << "at least a second of navigation at 200 Hz";
  for (int a = 0; a < 3; ++a) EXPECT_LE(r.peak_deg[a], tol_deg) << "angle " << a << " (pitch, roll, heading)";
  EXPECT_LE(r.worst_flagged_ratio, 3.0);
}

}  // namespace

TEST(DaemonFaults, StallStopsRotationThenRecoversThroughHome) {
  const std::string dir = temp_dir("stall");
  Daemon d(parse_config(short_daemon_config(dir, "[fault]\nstall_at_s = 3.5\nstall_for_s = 2.0\n" + record_keys(dir)),
                        "stall"));
  const int code = run_until(d, [](const DaemonStatus& st, const std::vector<Transition>& ts) {
    return saw(ts, DaemonState::kDegradedRotationStopped, DaemonState::kNavigating) && st.counters.outputs > 0 &&
           !st.flags.rotation_stopped && st.uptime_s > 12.0;
  });
  const auto ts = d.transitions();
  const DaemonStatus st = d.status();
  EXPECT_TRUE(saw(ts, DaemonState::kNavigating, DaemonState::kDegradedRotationStopped));
  EXPECT_TRUE(saw(ts, DaemonState::kDegradedRotationStopped, DaemonState::kNavigating));
  EXPECT_GE(st.counters.stalls, 1u);
  EXPECT_TRUE(st.flags.parked);
  EXPECT_EQ(code, 0);
  // The injected stall stops the simulated table within one IMU sample, a
  // rate step no real table makes. The simulator integrates that sample on
  // each side of the step (sensors/sim_rig.hpp); across it, its 3-point
  // Gauss rule was off by up to 0.22 of the sample's turn, and the peaks
  // here were 0.016 / 0.032-0.052 / 0.021-0.023 deg (7 runs). Now measured
  // 0.0004 / 0.0005-0.0015 / 0.0004-0.0010 deg (3 runs beside a build);
  // bound 0.01 deg, as for the other faults.
  expect_every_record_near_truth(dir, 0.01);
}

TEST(DaemonFaults, ImuGapMakesTheImuStaleThenRecovers) {
  const std::string dir = temp_dir("gap");
  Daemon d(parse_config(
      short_daemon_config(dir, "[fault]\nimu_gap_at_s = 4.0\nimu_gap_for_s = 1.5\n" + record_keys(dir)), "gap"));
  const int code = run_until(d, [](const DaemonStatus& st, const std::vector<Transition>& ts) {
    return saw(ts, DaemonState::kDegradedImuStale, DaemonState::kNavigating) && st.uptime_s > 7.0;
  });
  const DaemonStatus st = d.status();
  EXPECT_TRUE(saw(d.transitions(), DaemonState::kNavigating, DaemonState::kDegradedImuStale));
  EXPECT_TRUE(saw(d.transitions(), DaemonState::kDegradedImuStale, DaemonState::kNavigating));
  EXPECT_EQ(st.last.counters.gaps, 1u);
  EXPECT_GE(st.counters.imu_stale_episodes, 1u);  // a loaded machine may add a hiccup of its own
  EXPECT_EQ(code, 0);
  // The gap is bridged with the encoders. Measured 0.0013 / 0.0027-0.0038 /
  // 0.0043-0.0052 deg idle and under a -j2 build (6 runs); bound 3 times that.
  expect_every_record_near_truth(dir, 0.015);
}

TEST(DaemonFaults, BadSampleBurstIsRejectedCountedAndRecovered) {
  // 300 bad samples at 200 Hz: 1.5 s without a usable one, beyond the 0.5 s stale timeout.
  const std::string dir = temp_dir("bad");
  Daemon d(parse_config(
      short_daemon_config(dir, "[fault]\nbad_samples_at_s = 4.0\nbad_samples_count = 300\n" + record_keys(dir)),
      "bad"));
  const int code = run_until(d, [](const DaemonStatus& st, const std::vector<Transition>& ts) {
    return saw(ts, DaemonState::kDegradedImuStale, DaemonState::kNavigating) && st.uptime_s > 7.0;
  });
  const DaemonStatus st = d.status();
  EXPECT_TRUE(saw(d.transitions(), DaemonState::kDegradedImuStale, DaemonState::kNavigating));
  EXPECT_EQ(st.last.counters.rejected_nonfinite, 100u);
  EXPECT_EQ(st.last.counters.rejected_out_of_range, 100u);
  EXPECT_EQ(st.last.counters.rejected_saturated, 100u);
  EXPECT_EQ(code, 0);
  // Measured 0.0013 / 0.0017-0.0041 / 0.0044 deg idle and under a -j2 build
  // (6 runs); bound 3 times that.
  expect_every_record_near_truth(dir, 0.015);
}

TEST(DaemonFaults, ClockJumpIsAbsorbedWithoutLeavingNavigation) {
  const std::string dir = temp_dir("jump");
  Daemon d(parse_config(
      short_daemon_config(dir, "[fault]\nclock_jump_at_s = 4.0\nclock_jump_s = 5.0\n" + record_keys(dir)), "jump"));
  const int code =
      run_until(d, [](const DaemonStatus& st, const std::vector<Transition>&) { return st.uptime_s > 7.0; });
  const DaemonStatus st = d.status();
  EXPECT_EQ(st.last.counters.clock_jumps, 1u);
  EXPECT_EQ(st.last.counters.gaps, 0u);
  EXPECT_FALSE(saw(d.transitions(), DaemonState::kNavigating, DaemonState::kDegradedRotationStopped));
  EXPECT_EQ(code, 0);
  // Measured 0.0008 / 0.0023-0.0035 / 0.0006-0.0029 deg idle and under a
  // -j2 build (6 runs); bound 3 times that, the 0.01 deg.
  expect_every_record_near_truth(dir, 0.01);
}

TEST(Lifecycle, StatesFollowTheDocumentedPrecedence) {
  LifecycleInputs in;
  in.nav = NavState::kNavigating;
  EXPECT_EQ(next_state(DaemonState::kAligning, in), DaemonState::kNavigating);
  in.rotation_stopped = true;
  EXPECT_EQ(next_state(DaemonState::kNavigating, in), DaemonState::kDegradedRotationStopped);
  in.imu_stale = true;  // stale wins over rotation stopped
  EXPECT_EQ(next_state(DaemonState::kNavigating, in), DaemonState::kDegradedImuStale);
  in.stop_requested = true;
  EXPECT_EQ(next_state(DaemonState::kNavigating, in), DaemonState::kParking);
  in.parked = true;
  EXPECT_EQ(next_state(DaemonState::kParking, in), DaemonState::kStopped);
  EXPECT_EQ(next_state(DaemonState::kStopped, LifecycleInputs{}), DaemonState::kStopped);
}

TEST(Lifecycle, AStopParksThenStopsOnceParkedOrAtTheParkingBound) {
  Lifecycle life(3.0);  // parking gets 2 s
  LifecycleInputs in;
  in.nav = NavState::kNavigating;
  std::optional<Transition> t = life.update(in, 0, 0.0);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->from, DaemonState::kStarting);
  EXPECT_EQ(t->to, DaemonState::kNavigating);
  EXPECT_FALSE(life.update(in, 1, 0.0).has_value()) << "no change, no transition";
  EXPECT_TRUE(life.begin_stop(1'000'000'000));
  EXPECT_FALSE(life.begin_stop(1'500'000'000)) << "the first stop request counts";
  EXPECT_TRUE(life.stopping());
  t = life.update(in, 1'000'000'001, 1.0);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->to, DaemonState::kParking);
  EXPECT_FALSE(life.update(in, 3'000'000'000, 3.0).has_value()) << "within the bound, not parked yet";
  t = life.update(in, 3'000'000'001, 3.0);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->to, DaemonState::kStopped);
  EXPECT_EQ(t->t_s, 3.0);
}

TEST(DaemonHeading, WithoutAReferenceTheHeadingIsUnknownUntilSetHeading) {
  const std::string dir = temp_dir("no-heading");
  Daemon d(
      parse_config(with_keys(short_daemon_config(dir, record_keys(dir)), "[estimator]", "heading_source = \"none\"\n"),
                   "no-heading"));
  ASSERT_EQ(d.start(), "");
  DaemonStatus st = wait_for(
      d,
      [](const DaemonStatus& s) {
        return s.state == DaemonState::kNavigating && s.last.state == NavState::kNavigating && s.uptime_s > 3.0;
      },
      kMaxWait);
  ASSERT_EQ(st.last.state, NavState::kNavigating);
  EXPECT_FALSE(st.last.flags.heading_known);
  EXPECT_EQ(st.last.sigma_deg[2], 180.0);
  EXPECT_LT(st.last.sigma_deg[0], 5.0) << "pitch and roll are known (the 1-sigma model's 2 deg rotation residual)";
  EXPECT_FALSE(st.flags.heading_set);
  EXPECT_NEAR(st.last.pitch_deg, kTruthPitch, 0.1);
  EXPECT_NEAR(st.last.roll_deg, kTruthRoll, 0.1);

  d.commands().post({DaemonCommand::Kind::kSetHeading, kTruthHeading});
  st = wait_for(
      d, [](const DaemonStatus& s) { return s.last.flags.heading_known; }, kMaxWait);
  d.request_stop("test");
  EXPECT_EQ(d.join(), 0);
  EXPECT_TRUE(st.last.flags.heading_known);
  EXPECT_LT(st.last.sigma_deg[2], 180.0);
  EXPECT_TRUE(st.flags.heading_set);
  // Measured 0.0017 / 0.0037-0.0040 / 0.0039 deg (heading once set) idle and under
  // a -j2 build (6 runs); bound 2.5 times that, the 0.01 deg.
  expect_every_record_near_truth(dir, 0.01);
}

TEST(DaemonScheme, TheConfiguredSchemeRunsAndSetsTheLevellingCycle) {
  // Two 2 s steps: a 4 s cycle to level over (the paper's 16 would take 32 s).
  const std::string dir = temp_dir("scheme");
  std::string cfg = with_keys(short_daemon_config(dir, record_keys(dir)), "[motor]", "scheme = [\"z+\", \"z-\"]\n");
  cfg.replace(cfg.find("level_mode = \"static\""), 21, "level_mode = \"cycle\"");
  Daemon d(parse_config(cfg, "scheme"));
  const int code = run_until(d, [](const DaemonStatus& st, const std::vector<Transition>& ts) {
    return saw(ts, DaemonState::kAligning, DaemonState::kNavigating) && st.uptime_s > 7.0;
  });
  double aligned_s = -1.0;
  for (const Transition& t : d.transitions())
    if (t.from == DaemonState::kAligning && t.to == DaemonState::kNavigating) aligned_s = t.t_s;
  EXPECT_GT(aligned_s, 4.0);
  EXPECT_LT(aligned_s, 10.0) << "the paper16 cycle would be 32 s";
  EXPECT_EQ(code, 0);
  // Measured 0.0001 / 0.0001 / 0.0002-0.0033 deg idle and under a -j2 build
  // (6 runs); bound 3 times that, the 0.01 deg.
  expect_every_record_near_truth(dir, 0.01);
}

// Issue 12, defect 5: calibrate while the table homed after a park failed
// with a wrong reason and restarted the rotation. Parked means parked until
// resume: calibrate is refused while parking and while parked, saying so,
// and the table stays home; resume then restarts the scheme.
TEST(DaemonCommands, CalibrateWhileParkingOrParkedIsRefusedAndTheTableStaysParked) {
  Daemon d(parse_config(short_daemon_config(temp_dir("park-cal")), "park-cal"));
  ASSERT_EQ(d.start(), "");
  DaemonStatus st = wait_for(
      d, [](const DaemonStatus& s) { return s.state == DaemonState::kNavigating; }, kMaxWait);
  ASSERT_EQ(st.state, DaemonState::kNavigating);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // into the scheme's first 2 s step: turning
  d.commands().post({DaemonCommand::Kind::kPark, 0.0});
  st = wait_for(
      d, [](const DaemonStatus& s) { return s.state == DaemonState::kParking; }, kMaxWait);
  ASSERT_EQ(st.state, DaemonState::kParking);

  d.commands().post({DaemonCommand::Kind::kCalibrate, 0.0});  // while homing
  st = wait_for(
      d, [](const DaemonStatus& s) { return s.state == DaemonState::kParked; }, kMaxWait);
  EXPECT_EQ(st.state, DaemonState::kParked);
  EXPECT_TRUE(st.flags.parked);
  EXPECT_EQ(st.calibration, CalibrationState::kNone);
  EXPECT_EQ(st.detail, "calibrate refused: the table is parked until resume; send resume first");

  d.commands().post({DaemonCommand::Kind::kCalibrate, 0.0});  // and once parked
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  bool stayed = true;
  while (std::chrono::steady_clock::now() < until) {
    st = d.status();
    stayed = stayed && st.state == DaemonState::kParked && st.flags.parked && st.calibration == CalibrationState::kNone;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(stayed) << "state " << to_string(st.state) << ", calibration " << static_cast<int>(st.calibration);
  EXPECT_FALSE(saw(d.transitions(), DaemonState::kParking, DaemonState::kCalibrating));
  EXPECT_FALSE(saw(d.transitions(), DaemonState::kParked, DaemonState::kCalibrating));
  EXPECT_FALSE(saw(d.transitions(), DaemonState::kParking, DaemonState::kNavigating));

  d.commands().post({DaemonCommand::Kind::kResume, 0.0});
  st = wait_for(
      d, [](const DaemonStatus& s) { return s.state == DaemonState::kNavigating; }, kMaxWait);
  EXPECT_EQ(st.state, DaemonState::kNavigating);
  d.request_stop("test");
  EXPECT_EQ(d.join(), 0);
}
