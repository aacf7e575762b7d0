// rotahrsd with online gyro calibration (estimator.gyro_cal) and its
// default filter (ekf) on the simulated rig with the paper's constant gyro
// errors (15 deg/h bias, 0.2 % scale factor, 0.6 deg misalignment in the
// paper's sign pattern; 5 mg accelerometer bias): levelling takes the first
// rotation cycle, and from the second cycle on (all of navigation) the error
// against the simulator's truth stays at the calibrated level instead of the
// paper's 1.4-2.0 deg, and every record within 3 sigma.
// The run's record log then replays bit for bit over every NavOutput field.
//
// Built twice: the short variant (2 s steps, two navigating cycles, ~100 s) and
// the long one (ROTAHRS_GYRO_CAL_LONG: the paper's 8 s steps, 10 minutes;
// ctest -L long).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <thread>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "record/log_writer.hpp"
#include "record/replay.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using rotahrs::testing::TempTree;

namespace {

// Each build its own suite name: ctest names tests by it, and one name in
// both binaries gave the short run the long one's label, so that the
// ordinary suite (-LE long) never ran it.
#ifdef ROTAHRS_GYRO_CAL_LONG
constexpr double kStepS = 8.0;   // the paper's scheme: 128 s cycles
constexpr double kRunS = 600.0;  // levelling cycle + 3.7 navigating cycles
#define ROTAHRS_GYRO_CAL_SUITE DaemonGyroCal8sSteps
#else
constexpr double kStepS = 2.0;  // 32 s cycles
constexpr double kRunS = 3 * 16 * kStepS + 2.0;
#define ROTAHRS_GYRO_CAL_SUITE DaemonGyroCal
#endif

// Runs the daemon with the paper's errors and returns its summary; the log
// files in `files`. `filter` is estimator.filter ("" keeps the default).
daemon::RunSummary run_daemon(const TempTree& t, bool gyro_cal, const std::string& filter,
                              std::vector<std::filesystem::path>& files) {
  const std::string prefix = (t.root() / (gyro_cal ? "gcal" : "plain")).string();
  // [sim] keeps its defaults: the paper's constant errors.
  daemon::DaemonConfig cfg = daemon::parse_config(
      "[daemon]\nstate_dir = \"" + (t.root() / "state").string() +
          "\"\nlock_memory = false\nshutdown_bound_s = 30.0\n"
          "[imu]\npriority = 0\nstale_timeout_s = 0.5\n"
          "[motor]\npriority = 0\nstep_duration_s = " +
          std::to_string(kStepS) +
          "\n"
          "[estimator]\npriority = 0\nlevel_mode = \"cycle\"\nheading_source = \"sim\"\ngyro_cal = " +
          std::string(gyro_cal ? "true" : "false") + "\n" + (filter.empty() ? "" : "filter = \"" + filter + "\"\n") +
          "[record]\nenabled = true\nprefix = \"" + prefix + "\"\n[outputs]\nshm_name = \"\"\ndds_enabled = false\n",
      "gyro-cal test");
  EXPECT_EQ(cfg.estimator.nav.gyro_cal, gyro_cal);  // the daemon key reaches the navigator
  // A 2 s raised-cosine turn is below the calibrator's rest rate (0.5 deg/s)
  // for only 34 ms at each end, so a step must close after a shorter rest
  // than the 0.2 s that suits the paper's 8 s steps.
  if (kStepS < 4.0) cfg.estimator.nav.gyro_cal_settings.rest_hold_s = 0.02;
  cfg.daemon.run_for_s = kRunS;
  daemon::Daemon d(cfg);
  EXPECT_EQ(d.start(), "");
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(static_cast<long>(kRunS) + 60);
  while (!d.finished() && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(d.finished());
  d.request_stop("test");
  d.join();
  for (const auto& e : std::filesystem::directory_iterator(t.root())) {
    const std::string p = e.path().string();
    if (p.starts_with(prefix + "-") && p.ends_with(".000000.rlog"))
      files = record::log_files(p.substr(0, p.size() - std::string(".000000.rlog").size()));
  }
  return d.summary();
}

constexpr const char* kAngle[3] = {"pitch", "roll", "heading"};

}  // namespace

TEST(ROTAHRS_GYRO_CAL_SUITE, FromTheSecondCycleTheErrorStaysAtTheCalibratedLevelAndReplaysBitForBit) {
  TempTree t;
  std::vector<std::filesystem::path> files;
  const daemon::RunSummary on = run_daemon(t, true, "", files);
  ASSERT_FALSE(files.empty());

  // Every record of the run, replayed from its log, against the simulator's
  // truth (a static vehicle at the [sim] defaults).
  const daemon::SimSettings truth;
  record::LogReader reader(files);
  std::uint64_t gyro_cal_updates = 0, navigating = 0, extrapolated = 0;
  bool valid_at_end = false;
  double peak[3] = {0, 0, 0}, worst_ratio = 0.0;
  std::int64_t t0_ns = -1;
  const record::ReplayResult r = record::replay_log(reader, std::nullopt, [&](const NavOutput& o, const NavOutput*) {
    gyro_cal_updates = o.counters.gyro_cal_updates;
    valid_at_end = o.flags.gyro_cal_valid;
    if (t0_ns < 0) t0_ns = o.t_ns;
    // Until the stop at kRunS the table runs the scheme; the park after it is
    // one way and leaves an uncancelled error by design.
    if (o.state != NavState::kNavigating || static_cast<double>(o.t_ns - t0_ns) * 1e-9 > kRunS - 0.5) return;
    // The estimator flags a record whose encoder angles it had to extrapolate
    // or did not have (the motor thread was late on a loaded machine; a
    // missing angle gives a 180 deg sigma): counted, and held to its 1-sigma
    // only.
    const double e[3] = {o.pitch_deg - truth.pitch_deg, o.roll_deg - truth.roll_deg,
                         wrap_deg_180(o.heading_deg - truth.heading_deg)};
    for (int a = 0; a < 3; ++a) worst_ratio = std::max(worst_ratio, std::abs(e[a]) / o.sigma_deg[a]);
    if (o.flags.encoder_extrapolated || o.flags.table_unknown) {
      ++extrapolated;
      return;
    }
    ++navigating;
    for (int a = 0; a < 3; ++a) peak[a] = std::max(peak[a], std::abs(e[a]));
  });
  std::cout << "[ gyro-cal ] " << kStepS << " s steps, " << kRunS << " s: peak |error| over " << navigating
            << " navigating records " << peak[0] << " / " << peak[1] << " / " << peak[2]
            << " deg (pitch / roll / heading); " << extrapolated
            << " records flagged extrapolated or unknown; worst |error| / sigma " << worst_ratio << "; "
            << "daemon summary " << on.max_error_deg[0] << " / " << on.max_error_deg[1] << " / " << on.max_error_deg[2]
            << "\n";
  // Navigation ran for the cycles after levelling (200 Hz).
  EXPECT_GT(navigating, static_cast<std::uint64_t>(150.0 * (kRunS - 16.0 * kStepS - 2.0)));
  // The bound; the paper's scheme without calibration gives 1.4-2.0.
  // Measured (short variant, 3 runs beside a -j2 build, load 4-6 on 2
  // cores): 0.007-0.010 / 0.022-0.119 / 0.041-0.048 deg; the 0.119 was one
  // unflagged record of one run, the others' roll stayed at 0.023. The long
  // run gave 0.061 / 0.077 / 0.087 (README.md). So the bound stays 0.15: the
  // calibrated level itself (0.02-0.05 deg) would allow 0.1, but not the
  // late encoder samples of a loaded machine.
  for (int a = 0; a < 3; ++a) EXPECT_LE(peak[a], 0.15) << kAngle[a];
  EXPECT_LE(worst_ratio, 3.0) << "every navigating record within 3 sigma";

  EXPECT_TRUE(r.settings_from_log);
  EXPECT_EQ(r.identical, r.live_outputs) << "every field of every estimate";
  EXPECT_TRUE(r.clean());
  // One fit per cycle end: after the levelling cycle and each navigating one.
  EXPECT_GE(gyro_cal_updates, 2u);
  EXPECT_TRUE(valid_at_end);
  std::cout << "[ gyro-cal ] replay: " << r.identical << " of " << r.live_outputs << " records bit-identical, "
            << gyro_cal_updates << " fits applied\n";
}

#ifdef ROTAHRS_GYRO_CAL_LONG
// The same run with the paper's scheme alone: no calibration and no Kalman
// filter, whose table rate reference (docs/estimator.md) would calibrate
// scale factor and misalignment too.
TEST(ROTAHRS_GYRO_CAL_SUITE, WithoutCalibrationThePaperErrorsRemain) {
  TempTree t;
  std::vector<std::filesystem::path> files;
  const daemon::RunSummary off = run_daemon(t, false, "paper", files);
  std::cout << "[ gyro-cal ] off: peak |error| while navigating " << off.max_error_deg[0] << " / "
            << off.max_error_deg[1] << " / " << off.max_error_deg[2] << " deg\n";
  EXPECT_GT(std::max({off.max_error_deg[0], off.max_error_deg[1], off.max_error_deg[2]}), 1.0);
}
#endif
