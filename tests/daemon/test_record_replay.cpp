// Record and replay: an in-process simulated daemon run with the recorder on,
// then record::replay_log over its log. Truth: the live estimates recorded in
// the log and the daemon's own output counter.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <thread>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "record/log_writer.hpp"
#include "record/replay.hpp"
#include "tests/daemon/daemon_test_config.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using rotahrs::testing::TempTree;

namespace {

struct RunResult {
  std::uint64_t outputs = 0, imu_samples = 0;
  std::vector<std::filesystem::path> files;
};

// Runs the daemon for run_s (bounded: gives up after 60 s) with the recorder
// on, logging to <root>/<name>-...; backends() may change the backends;
// midway() runs once, half-way through (commands); midway_s: when, if not
// half-way. estimator, step_s: as short_daemon_config's.
RunResult record_run(const TempTree& t, double run_s, const std::string& record_extra, const std::string& name = "run",
                     const std::function<void(daemon::DaemonConfig&)>& backends = {},
                     const std::function<void(daemon::Daemon&)>& midway = {},
                     const std::string& estimator = "level_mode = \"static\"\nstatic_level_s = 1.0\n",
                     const std::string& step_s = "2.0", double midway_s = -1.0) {
  const std::string cfg_text =
      short_daemon_config((t.root() / "state").string(),
                          "[record]\nenabled = true\nprefix = \"" + (t.root() / name).string() +
                              "\"\nmax_file_bytes = 262144\n" + record_extra,
                          "shm_name = \"\"\ndds_enabled = false\n", estimator, step_s);
  daemon::DaemonConfig cfg = daemon::parse_config(cfg_text + "", "test");
  cfg.daemon.run_for_s = run_s;
  if (backends) backends(cfg);
  daemon::Daemon d(cfg);
  EXPECT_EQ(d.start(), "");
  const auto started = std::chrono::steady_clock::now();
  const auto give_up = started + std::chrono::seconds(60);
  const auto half =
      started + std::chrono::milliseconds(static_cast<long>((midway_s >= 0.0 ? midway_s : 0.5 * run_s) * 1000.0));
  bool midway_done = !midway;
  while (!d.finished() && std::chrono::steady_clock::now() < give_up) {
    if (!midway_done && std::chrono::steady_clock::now() >= half) {
      midway(d);
      midway_done = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(d.finished());
  d.request_stop("test");
  d.join();
  RunResult r;
  r.outputs = d.status().counters.outputs;
  r.imu_samples = d.status().counters.imu_samples;
  for (const auto& e : std::filesystem::directory_iterator(t.root()))
    if (e.path().filename().string().starts_with(name + "-") && e.path().string().ends_with(".000000.rlog"))
      r.files = record::log_files(e.path().string().substr(0, e.path().string().size() - 12));
  return r;
}

// What the daemon estimated live, as its recorder logged it.
std::vector<NavOutput> live_outputs(const std::vector<std::filesystem::path>& files) {
  std::vector<NavOutput> out;
  record::LogReader reader(files);
  record::replay_log(reader, std::nullopt, [&](const NavOutput&, const NavOutput* live) {
    if (live != nullptr) out.push_back(*live);
  });
  return out;
}

std::string log_prefix(const std::filesystem::path& first_file) {
  const std::string s = first_file.string();
  return s.substr(0, s.size() - std::string(".000000.rlog").size());
}

}  // namespace

TEST(RecordReplay, DaemonRunReplaysBitIdenticallyAndCorruptionIsReportedAndSkipped) {
  TempTree t;
  const RunResult run = record_run(t, 6.0, "");
  ASSERT_GT(run.files.size(), 1u) << "expected rotation into several files";
  ASSERT_GT(run.outputs, 600u);  // 200 Hz for ~5 s of output

  record::LogReader reader(run.files);
  const record::ReplayResult r = record::replay_log(reader, std::nullopt);
  EXPECT_TRUE(r.settings_from_log);
  EXPECT_EQ(r.issue_count, 0u);
  EXPECT_EQ(r.recorder_losses, 0u);
  // The status counter is sampled before the last few estimator passes.
  EXPECT_GE(r.live_outputs, run.outputs) << "every estimate the daemon produced is in the log";
  EXPECT_LE(r.live_outputs, run.outputs + 20);
  EXPECT_EQ(r.compared, r.live_outputs);
  EXPECT_EQ(r.identical, r.live_outputs);
  EXPECT_EQ(r.mismatches, 0u);
  EXPECT_EQ(r.replayed_outputs, r.live_outputs);
  EXPECT_TRUE(r.clean());
  std::cout << "[ replay ] " << r.records << " records, " << r.identical << " of " << r.live_outputs
            << " estimates bit-identical\n";

  // Corrupt a copy of the second file in its middle: reported with file and
  // byte offset, and the replay goes on with the records after it.
  const std::filesystem::path copy = t.root() / "corrupt.000001.rlog";
  std::filesystem::copy_file(run.files[1], copy);
  const auto size = std::filesystem::file_size(copy);
  const std::uint64_t at = size / 2;
  {
    std::fstream f(copy, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(at));
    const char junk[8] = {'\xde', '\xad', '\xbe', '\xef', '\xde', '\xad', '\xbe', '\xef'};
    f.write(junk, sizeof junk);
  }
  std::vector<std::filesystem::path> bad = run.files;
  bad[1] = copy;
  record::LogReader bad_reader(bad);
  const record::ReplayResult rb = record::replay_log(bad_reader, std::nullopt);
  ASSERT_GE(rb.issue_count, 1u);
  EXPECT_EQ(rb.issues[0].file, copy.string());
  EXPECT_LE(rb.issues[0].offset, at + 8);
  EXPECT_GE(rb.issues[0].offset + record::kMaxRecordBytes, at);
  EXPECT_FALSE(rb.clean());
  // At most a couple of records were lost: the rest of the run is still there.
  EXPECT_GE(rb.records + 4, r.records);
  EXPECT_LT(rb.records, r.records);
}

TEST(RecordReplay, ARunWithHeadingCommandsStillReplaysBitIdentically) {
  // set-heading changes the Navigator between two passes; the recorder logs
  // it there and the replay applies it there.
  TempTree t;
  const RunResult run = record_run(t, 8.0, "", "cmd", {}, [](daemon::Daemon& d) {
    d.commands().post({daemon::DaemonCommand::Kind::kSetHeading, 123.5});
  });
  record::LogReader reader(run.files);
  const record::ReplayResult r = record::replay_log(reader, std::nullopt);
  EXPECT_GE(r.nav_requests, 1u) << "the heading command is in the log";
  EXPECT_GT(r.live_outputs, 600u);
  EXPECT_EQ(r.identical, r.live_outputs);
  EXPECT_EQ(r.mismatches, 0u);
  // The command took effect: the last live heading is the commanded one
  // (a static vehicle; levelling error aside).
  const std::vector<NavOutput> live = live_outputs(run.files);
  ASSERT_FALSE(live.empty());
  EXPECT_NEAR(wrap_deg_180(live.back().heading_deg - 123.5), 0.0, 0.5);
}

TEST(RecordReplay, AGyrocompassCommandFindsNorthAndReplaysBitIdentically) {
  // The command while navigating (an 8 s cycle, levelled after one): the
  // navigator aligns again at rest and takes its heading from the Earth
  // rate, 2 cycles here; the replay applies the request where the daemon did.
  TempTree t;
  const RunResult run = record_run(
      t, 30.0, "", "gc", {},
      [](daemon::Daemon& d) {
        d.commands().post({daemon::DaemonCommand::Kind::kGyrocompass, 0.0});
      },
      "level_mode = \"cycle\"\ngyrocompass_budget_s = 16.0\n", "0.5", 10.0);
  record::LogReader reader(run.files);
  const record::ReplayResult r = record::replay_log(reader, std::nullopt);
  EXPECT_GE(r.nav_requests, 1u) << "the gyrocompass request is in the log";
  EXPECT_EQ(r.identical, r.live_outputs);
  EXPECT_EQ(r.mismatches, 0u);
  const std::vector<NavOutput> live = live_outputs(run.files);
  ASSERT_FALSE(live.empty());
  // It aligned again (records after the command not navigating) and ended navigating with the heading known.
  const auto aligning_after_command = [&](const NavOutput& o) {
    return o.state == NavState::kAligning && o.t_ns > live.front().t_ns + 11'000'000'000;
  };
  const auto realigning = std::count_if(live.begin(), live.end(), aligning_after_command);
  EXPECT_GT(realigning, 200 * 10) << "records aligning after the command";
  EXPECT_EQ(live.back().state, NavState::kNavigating);
  EXPECT_TRUE(live.back().flags.heading_known);
  // The error-free rig's gyros see the Earth rate alone: north to a small
  // fraction of a degree when the gyrocompass had all its samples. On a
  // loaded machine the motor thread ran late once, the gyrocompass lost the
  // samples whose table angles were unknown or a guess, and it said so:
  // 0.31 deg off with a 1-sigma of 0.8; then its 1-sigma is what it is held to.
  // (Between the encoder samples the angles come from the commanded profile:
  // along the line through them, a command mid-turn with the motor thread a
  // few ms late put north 2.27 deg off at a 1-sigma of 8 in a CI run, all
  // samples there.)
  const daemon::SimSettings truth = daemon::DaemonConfig{}.sim;
  const NavOutput& end = live.back();
  const double north_error_deg = wrap_deg_180(end.heading_deg - truth.heading_deg);
  EXPECT_LE(std::abs(north_error_deg), 3.0 * end.sigma_deg[2]);
  // Counted from the last record before the alignment the command started.
  const auto navigating =
      std::find_if(live.begin(), live.end(), [](const NavOutput& o) { return o.state == NavState::kNavigating; });
  const auto realigned =
      std::find_if(navigating, live.end(), [](const NavOutput& o) { return o.state == NavState::kAligning; });
  ASSERT_NE(realigned, live.end());
  ASSERT_NE(realigned, live.begin());
  const NavCounters& c0 = std::prev(realigned)->counters;
  const bool all_samples = end.counters.table_unknown == c0.table_unknown &&
                           end.counters.encoder_extrapolated == c0.encoder_extrapolated &&
                           end.counters.gaps == c0.gaps && end.counters.clock_jumps == c0.clock_jumps;
  if (all_samples) {
    EXPECT_NEAR(north_error_deg, 0.0, 0.02);
  }
  std::cout << "[ gyrocompass ] north " << north_error_deg << " deg off, 1-sigma " << end.sigma_deg[2]
            << (all_samples ? "" : " (samples lost under load)") << "\n";
  // And every record marked valid within 3 sigma of the truth (a static vehicle).
  double worst_ratio = 0.0, worst_t_s = 0.0;
  std::size_t worst_axis = 0;
  for (const NavOutput& o : live) {
    if (o.state != NavState::kNavigating) continue;
    const double err[3] = {o.pitch_deg - truth.pitch_deg, o.roll_deg - truth.roll_deg,
                           wrap_deg_180(o.heading_deg - truth.heading_deg)};
    for (std::size_t a = 0; a < 3; ++a) {
      const double ratio = std::abs(err[a]) / (3.0 * o.sigma_deg[a]);
      if (ratio <= worst_ratio) continue;
      worst_ratio = ratio;
      worst_axis = a;
      worst_t_s = static_cast<double>(o.t_ns - live.front().t_ns) * 1e-9;
    }
  }
  EXPECT_LE(worst_ratio, 1.0) << "axis " << worst_axis << " (pitch, roll, heading) at " << worst_t_s << " s";
}

TEST(RecordReplay, TinyRingDropsAndCountsButNeverBlocksTheEstimator) {
  TempTree t;
  const RunResult run = record_run(t, 3.0, "ring_capacity = 8\n");
  ASSERT_FALSE(run.files.empty());
  // The estimator ran at full rate although the recorder could not keep up.
  EXPECT_GT(run.imu_samples, 300u);
  record::LogReader reader(run.files);
  const record::ReplayResult r = record::replay_log(reader, std::nullopt);
  EXPECT_GT(r.recorder_losses, 0u) << "the losses are marked in the log";
  EXPECT_FALSE(r.clean());
}

// imu.backend = motor.backend = "replay" on a log of a short live run: the
// replaying daemon (itself recording) estimates what the live one did, from
// the same IMU samples (the runs' time offset is one constant, the replay's
// t0 shift). Compared up to the live run's stop: after it the two daemons
// park on their own housekeeping ticks, and the replay table then follows
// its own commands (ReplayTable), so the parking estimates differ by design.
// Before it, once the table turns, exact equality depends on the pacing: the
// replaying daemon's own motor and estimator loops decide which encoder
// samples each estimator pass finds (ReplayTable hands them out at its ticks,
// never early), and a late one changes the table angle used (extrapolated,
// or a switch of rotation_active on another pass). Measured in the
// ordinary build: 780 of 780 bit-identical in each of three runs beside a
// long test (2026-12-23), but 393 of 780 in one loaded run; under ASan the
// first difference came between output 209 and 780. Even the levelling,
// with the table still, differed under load (2026-12-24, beside a build:
// first difference at 98, 31 samples extrapolated in the replay, 1 live):
// a sample processed without its encoder sample is left out of the
// levelling. What holds in every run, and is asserted: the same IMU samples
// throughout, and no estimate differs before the table angles, their
// extrapolation flags or rotation_active do, i.e. the estimates differ only
// where the timing of the encoder samples or of the motor's status did. The
// counts are reported. Bit-identity
// whatever the pacing needs the replay to hand each pass the encoder
// samples its recorded pass had (EstimatorStepRecord), which `rotahrs
// replay` does and the replay backends, paced in real time, do not.
TEST(RecordReplay, ReplayBackendsReproduceTheRecordedEstimates) {
  TempTree t;
  constexpr double kLiveRunS = 4.0;
  const RunResult live = record_run(t, kLiveRunS, "");
  ASSERT_FALSE(live.files.empty());
  const std::vector<NavOutput> recorded = live_outputs(live.files);

  ASSERT_FALSE(recorded.empty());
  // The replay outlasts the whole live log, parking included (which first
  // finishes the turn in progress, so its length varies).
  const double live_log_s = static_cast<double>(recorded.back().t_ns - recorded.front().t_ns) * 1e-9;
  const RunResult again = record_run(t, live_log_s + 1.0, "", "again", [&](daemon::DaemonConfig& c) {
    c.imu.backend = daemon::ImuBackend::kReplay;
    c.motor.backend = daemon::MotorBackend::kReplay;
    c.replay.log = log_prefix(live.files.front());
    c.motor.rate_hz = 2.0 * c.imu.rate_hz;  // two ticks per recorded encoder sample: a due one never waits long
  });
  ASSERT_FALSE(again.files.empty());
  const std::vector<NavOutput> replayed = live_outputs(again.files);
  ASSERT_GE(replayed.size(), recorded.size());

  // The outputs before the live stop (first output ~ t0; 0.1 s margin for the housekeeping tick).
  std::size_t before_stop = 0;
  while (before_stop < recorded.size() &&
         static_cast<double>(recorded[before_stop].t_ns - recorded.front().t_ns) * 1e-9 < kLiveRunS - 0.1)
    ++before_stop;
  ASSERT_GT(before_stop, 700u);  // 200 Hz for 3.9 s

  const std::int64_t shift_ns = replayed.front().t_ns - recorded.front().t_ns;
  std::size_t identical = 0, first_difference = before_stop, first_table_difference = before_stop;
  std::size_t extrapolated_live = 0, extrapolated_replay = 0;
  for (std::size_t k = 0; k < before_stop; ++k) {
    const NavOutput &a = recorded[k], &b = replayed[k];
    ASSERT_EQ(b.t_ns - a.t_ns, shift_ns) << "output " << k << " comes from another IMU sample";
    const double d_deg = std::max({std::abs(a.pitch_deg - b.pitch_deg), std::abs(a.roll_deg - b.roll_deg),
                                   std::abs(std::remainder(a.heading_deg - b.heading_deg, 360.0))});
    const bool same = std::memcmp(&a.q_d_n, &b.q_d_n, sizeof a.q_d_n) == 0 && a.state == b.state &&
                      std::memcmp(&a.table, &b.table, sizeof a.table) == 0;
    if (same) ++identical;
    extrapolated_live += a.flags.encoder_extrapolated ? 1 : 0;
    extrapolated_replay += b.flags.encoder_extrapolated ? 1 : 0;
    if ((!same || d_deg > 1e-12) && first_difference == before_stop) first_difference = k;
    const bool same_table = std::memcmp(&a.table, &b.table, sizeof a.table) == 0 &&
                            a.flags.encoder_extrapolated == b.flags.encoder_extrapolated &&
                            a.flags.table_unknown == b.flags.table_unknown &&
                            a.flags.rotation_active == b.flags.rotation_active;
    if (!same_table && first_table_difference == before_stop) first_table_difference = k;
  }
  std::cout << "[ replay backends ] " << before_stop << " estimates before the live stop: " << identical
            << " bit-identical, first difference at " << first_difference << "; table angles extrapolated (no encoder"
            << " sample in time) live " << extrapolated_live << ", replay " << extrapolated_replay
            << "; first table difference at " << first_table_difference << "\n";
  // A flag alone may differ first (a still table extrapolates to the same angle).
  EXPECT_GE(first_difference, first_table_difference)
      << "an estimate differs where the encoder samples of both runs were the same";
}
