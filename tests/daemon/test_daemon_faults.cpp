// The daemon in-process on the simulated rig, with injected faults: each
// ends in its documented degraded state and recovers, and the attitude stays
// right against the simulator's truth (the configured vehicle attitude).
// Also the configuration's effect on a run: no heading reference
// (heading_source = "none") and a rotary scheme from motor.scheme.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "tests/daemon/daemon_test_config.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

namespace {

constexpr double kTruthPitch = 2.0, kTruthRoll = -1.0, kTruthHeading = 30.0;  // the [sim] defaults
constexpr auto kMaxWait = std::chrono::seconds(40);                           // bounds each test's run time

std::string temp_dir(const char* name) {
  const auto d = std::filesystem::temp_directory_path() /
                 (std::string("rotahrsd-test-") + name + "-" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}

bool saw(const std::vector<Transition>& ts, DaemonState from, DaemonState to) {
  for (const auto& t : ts)
    if (t.from == from && t.to == to) return true;
  return false;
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

// Waits (bounded by kMaxWait) until `done` holds for the status; the status then.
template <typename Done>
DaemonStatus wait_for(const Daemon& d, Done done) {
  const auto until = std::chrono::steady_clock::now() + kMaxWait;
  while (!done(d.status()) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return d.status();
}

// The short test config with more keys in one of its sections ("[motor]", "[estimator]").
std::string with_keys(std::string config, const std::string& section, const std::string& keys) {
  const std::size_t at = config.find(section + "\n");
  config.insert(at + section.size() + 1, keys);
  return config;
}

void expect_attitude_near_truth(const DaemonStatus& st, double tol_deg) {
  EXPECT_NEAR(st.last.pitch_deg, kTruthPitch, tol_deg);
  EXPECT_NEAR(st.last.roll_deg, kTruthRoll, tol_deg);
  EXPECT_NEAR(wrap_deg_180(st.last.heading_deg - kTruthHeading), 0.0, tol_deg);
}

}  // namespace

TEST(DaemonFaults, StallStopsRotationThenRecoversThroughHome) {
  Daemon d(
      parse_config(short_daemon_config(temp_dir("stall"), "[fault]\nstall_at_s = 3.5\nstall_for_s = 2.0\n"), "stall"));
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
  expect_attitude_near_truth(st, 0.1);
}

TEST(DaemonFaults, ImuGapMakesTheImuStaleThenRecovers) {
  Daemon d(
      parse_config(short_daemon_config(temp_dir("gap"), "[fault]\nimu_gap_at_s = 4.0\nimu_gap_for_s = 1.5\n"), "gap"));
  const int code = run_until(d, [](const DaemonStatus& st, const std::vector<Transition>& ts) {
    return saw(ts, DaemonState::kDegradedImuStale, DaemonState::kNavigating) && st.uptime_s > 7.0;
  });
  const DaemonStatus st = d.status();
  EXPECT_TRUE(saw(d.transitions(), DaemonState::kNavigating, DaemonState::kDegradedImuStale));
  EXPECT_TRUE(saw(d.transitions(), DaemonState::kDegradedImuStale, DaemonState::kNavigating));
  EXPECT_EQ(st.last.counters.gaps, 1u);
  EXPECT_GE(st.counters.imu_stale_episodes, 1u);  // a loaded machine may add a hiccup of its own
  EXPECT_EQ(code, 0);
  expect_attitude_near_truth(st, 0.1);  // the gap is bridged with the encoders
}

TEST(DaemonFaults, BadSampleBurstIsRejectedCountedAndRecovered) {
  // 300 bad samples at 200 Hz: 1.5 s without a usable one, beyond the 0.5 s stale timeout.
  Daemon d(parse_config(
      short_daemon_config(temp_dir("bad"), "[fault]\nbad_samples_at_s = 4.0\nbad_samples_count = 300\n"), "bad"));
  const int code = run_until(d, [](const DaemonStatus& st, const std::vector<Transition>& ts) {
    return saw(ts, DaemonState::kDegradedImuStale, DaemonState::kNavigating) && st.uptime_s > 7.0;
  });
  const DaemonStatus st = d.status();
  EXPECT_TRUE(saw(d.transitions(), DaemonState::kDegradedImuStale, DaemonState::kNavigating));
  EXPECT_EQ(st.last.counters.rejected_nonfinite, 100u);
  EXPECT_EQ(st.last.counters.rejected_out_of_range, 100u);
  EXPECT_EQ(st.last.counters.rejected_saturated, 100u);
  EXPECT_EQ(code, 0);
  expect_attitude_near_truth(st, 0.1);
}

TEST(DaemonFaults, ClockJumpIsAbsorbedWithoutLeavingNavigation) {
  Daemon d(parse_config(short_daemon_config(temp_dir("jump"), "[fault]\nclock_jump_at_s = 4.0\nclock_jump_s = 5.0\n"),
                        "jump"));
  const int code =
      run_until(d, [](const DaemonStatus& st, const std::vector<Transition>&) { return st.uptime_s > 7.0; });
  const DaemonStatus st = d.status();
  EXPECT_EQ(st.last.counters.clock_jumps, 1u);
  EXPECT_EQ(st.last.counters.gaps, 0u);
  EXPECT_FALSE(saw(d.transitions(), DaemonState::kNavigating, DaemonState::kDegradedRotationStopped));
  EXPECT_EQ(code, 0);
  expect_attitude_near_truth(st, 0.1);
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
  Daemon d(
      parse_config(with_keys(short_daemon_config(temp_dir("no-heading")), "[estimator]", "heading_source = \"none\"\n"),
                   "no-heading"));
  ASSERT_EQ(d.start(), "");
  DaemonStatus st = wait_for(d, [](const DaemonStatus& s) {
    return s.state == DaemonState::kNavigating && s.last.state == NavState::kNavigating && s.uptime_s > 3.0;
  });
  ASSERT_EQ(st.last.state, NavState::kNavigating);
  EXPECT_FALSE(st.last.flags.heading_known);
  EXPECT_EQ(st.last.sigma_deg[2], 180.0);
  EXPECT_LT(st.last.sigma_deg[0], 5.0) << "pitch and roll are known (the 1-sigma model's 2 deg rotation residual)";
  EXPECT_FALSE(st.flags.heading_set);
  EXPECT_NEAR(st.last.pitch_deg, kTruthPitch, 0.1);
  EXPECT_NEAR(st.last.roll_deg, kTruthRoll, 0.1);

  d.commands().post({DaemonCommand::Kind::kSetHeading, kTruthHeading});
  st = wait_for(d, [](const DaemonStatus& s) { return s.last.flags.heading_known; });
  d.request_stop("test");
  EXPECT_EQ(d.join(), 0);
  EXPECT_TRUE(st.last.flags.heading_known);
  EXPECT_LT(st.last.sigma_deg[2], 180.0);
  EXPECT_TRUE(st.flags.heading_set);
  expect_attitude_near_truth(st, 0.1);
}

TEST(DaemonScheme, TheConfiguredSchemeRunsAndSetsTheLevellingCycle) {
  // Two 2 s steps: a 4 s cycle to level over (the paper's 16 would take 32 s).
  std::string cfg = with_keys(short_daemon_config(temp_dir("scheme")), "[motor]", "scheme = [\"z+\", \"z-\"]\n");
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
  expect_attitude_near_truth(d.status(), 0.1);
}

// Issue 12, defect 5: calibrate while the table homed after a park failed
// with a wrong reason and restarted the rotation. Parked means parked until
// resume: calibrate is refused while parking and while parked, saying so,
// and the table stays home; resume then restarts the scheme.
TEST(DaemonCommands, CalibrateWhileParkingOrParkedIsRefusedAndTheTableStaysParked) {
  Daemon d(parse_config(short_daemon_config(temp_dir("park-cal")), "park-cal"));
  ASSERT_EQ(d.start(), "");
  DaemonStatus st = wait_for(d, [](const DaemonStatus& s) { return s.state == DaemonState::kNavigating; });
  ASSERT_EQ(st.state, DaemonState::kNavigating);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // into the scheme's first 2 s step: turning
  d.commands().post({DaemonCommand::Kind::kPark, 0.0});
  st = wait_for(d, [](const DaemonStatus& s) { return s.state == DaemonState::kParking; });
  ASSERT_EQ(st.state, DaemonState::kParking);

  d.commands().post({DaemonCommand::Kind::kCalibrate, 0.0});  // while homing
  st = wait_for(d, [](const DaemonStatus& s) { return s.state == DaemonState::kParked; });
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
  st = wait_for(d, [](const DaemonStatus& s) { return s.state == DaemonState::kNavigating; });
  EXPECT_EQ(st.state, DaemonState::kNavigating);
  d.request_stop("test");
  EXPECT_EQ(d.join(), 0);
}
