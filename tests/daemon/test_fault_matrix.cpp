// Issue 12's fault matrix on the one estimator pipeline: the daemon's
// settings and simulated rig (its sensor errors, with gyro noise), fed
// through estimator_step the way the daemon's threads and rings deliver
// samples, with each fault injected where it happens on the vehicle. Every
// record is judged against the simulator's truth: one marked valid
// (navigating) must have |error| <= 3 sigma on each angle, the rest must say
// they are not valid; and the estimator must be navigating again at the end.
//
// Faults (each at 0.5, 1, 3, 10 and 30 s where a length applies):
//   freeze      the whole process stopped (SIGSTOP, debugger, VM pause): the
//               motor loop skips the periods it missed, the IMU loop catches
//               up with its old stamps until the IMU ring is full;
//   starve      the estimator thread starved of CPU: the IMU and motor
//               threads keep sampling into their rings until they are full;
//   imu_gap     the IMU delivers nothing; encoders go on;
//   enc_gap     the encoders deliver nothing; the IMU goes on;
//   jump        the IMU clock jumps forward or back (+-0.5 s, +-5 s);
//   drop, dup   every 5th IMU sample lost or delivered twice for 10 s.
// Phases: while levelling, navigating at a dwell, navigating mid-turn, and
// with the table stopped (rotation inactive, a degraded state of the daemon).
// Both filters run: the daemon's default (ekf) and the paper's.
//
// The daemon's recorder logs every ekf case as the daemon's estimator
// thread does (daemon/recorder.hpp), and record::replay_log, what `rotahrs
// replay` runs, replays the log: it must reproduce every record bit for bit,
// and the replayed records are judged against the truth again, so a found
// case is a regression test of the replay as well.
//
// The long variant (ROTAHRS_FAULT_MATRIX_LONG, ctest -L long) runs the
// daemon's default 8 s steps; the CI one 2 s steps, a shorter cycle that
// keeps every phase and fault (levelling is one cycle, so 4x faster).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/recorder.hpp"
#include "daemon/sim_backends.hpp"
#include "estimator/estimator_step.hpp"
#include "estimator/navigator.hpp"
#include "record/log_writer.hpp"
#include "record/replay.hpp"
#include "sensors/error_model.hpp"
#include "sensors/sim_rig.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

namespace {

#ifdef ROTAHRS_FAULT_MATRIX_LONG
constexpr double kStepS = 8.0;
#else
constexpr double kStepS = 2.0;
#endif
constexpr std::int64_t kT0Ns = 1'000'000'000;  // monotonic clocks do not start at zero

enum class FaultKind { kNone, kFreeze, kStarve, kImuGap, kEncoderGap, kClockJump, kDrop, kDuplicate };
enum class Phase { kLevelling, kDwell, kTurn, kTableStopped };

const char* name(FaultKind k) {
  switch (k) {
    case FaultKind::kNone:
      return "none";
    case FaultKind::kFreeze:
      return "freeze";
    case FaultKind::kStarve:
      return "starve";
    case FaultKind::kImuGap:
      return "imu_gap";
    case FaultKind::kEncoderGap:
      return "enc_gap";
    case FaultKind::kClockJump:
      return "jump";
    case FaultKind::kDrop:
      return "drop";
    case FaultKind::kDuplicate:
      return "dup";
  }
  return "?";
}

const char* name(Phase p) {
  switch (p) {
    case Phase::kLevelling:
      return "levelling";
    case Phase::kDwell:
      return "dwell";
    case Phase::kTurn:
      return "mid-turn";
    case Phase::kTableStopped:
      return "table-stopped";
  }
  return "?";
}

struct Fault {
  FaultKind kind = FaultKind::kNone;
  double length_s = 0.0;  // how long it lasts; for a clock jump, the jump (signed)
};

struct Outcome {
  std::uint64_t records = 0, judged = 0, violations = 0;
  double worst_ratio = 0.0;        // max |error| / (3 sigma) over records marked valid
  double recovery_s = 0.0;         // fault end to the last record not navigating (0: never left)
  double final_error_deg = 180.0;  // worst angle of the last record
  double final_sigma_deg = 180.0;  // largest 1-sigma of the last record
  NavState final_state = NavState::kWaiting;
  std::uint64_t realignments = 0, gaps = 0, clock_jumps = 0, table_unknown = 0;
  // The recorded log's replay (recorded cases only).
  bool replayed = false;
  record::ReplayResult replay;
  std::uint64_t replay_violations = 0;
};

// The daemon's configuration as shipped, on its simulated rig, with white
// gyro noise at the paper's figure (which the 1-sigma model assumes).
DaemonConfig rig_config(FilterKind filter) {
  DaemonConfig cfg;
  cfg.motor.step_duration_s = kStepS;
  cfg.sim.gyro_noise_deg_s_rthz = 0.009;
  cfg.estimator.nav.filter = filter;
  return cfg;
}

// Every record kept: a ring large enough for the test's pace (see run()).
const RecordSettings kRecording{.enabled = true, .prefix = "", .max_file_bytes = 64 << 20, .ring_capacity = 1 << 16};

class Harness {
 public:
  Harness(const DaemonConfig& cfg, double stop_table_at_s)
      : cfg_(cfg),
        seq_(rotary_scheme(cfg.motor)),
        stop_table_at_s_(stop_table_at_s),
        rig_(sim_rig_settings(cfg.sim), sim_vehicle(cfg.sim), [this](double t) { return table_at(t); }),
        gyro_(sim_gyro_errors(cfg.sim), sensors::derive_seed(cfg.sim.seed, 1)),
        accel_(sim_accel_errors(cfg.sim), sensors::derive_seed(cfg.sim.seed, 2)),
        nav_(navigator_settings(cfg)) {
    // What the motor thread would command: the scheme from home, held where it stops.
    const TableAngles stopped = seq_.at(stop_table_at_s_).angles;
    plan_ = PlanPair{{TablePlan::Kind::kScheme, 0.0, {}, {}, 0.0},
                     {TablePlan::Kind::kHold, stop_table_at_s_, stopped, stopped, 0.0},
                     stop_table_at_s_};
  }

  const motor::Sequencer& sequencer() const { return seq_; }

  // Runs [0, duration_s] with `fault` starting at fault_at_s; with a
  // record_prefix, records it as the daemon does and replays the log.
  Outcome run(Fault fault, double fault_at_s, double duration_s, const std::filesystem::path& record_prefix = {}) {
    const double dt = 1.0 / cfg_.imu.rate_hz, de = 1.0 / cfg_.motor.rate_hz, tick = 1.0 / cfg_.estimator.poll_rate_hz;
    const auto imu_capacity = static_cast<std::size_t>(cfg_.rings.imu_capacity);
    const auto encoder_capacity = static_cast<std::size_t>(cfg_.rings.encoder_capacity);
    const double fault_end_s = fault_at_s + (fault.kind == FaultKind::kClockJump ? 0.0 : fault.length_s);
    const auto inside = [&](double t) { return t >= fault_at_s && t < fault_end_s; };
    Outcome o;
    double last_not_navigating_s = -1.0;
    std::deque<ImuSample> imu_ring;
    std::deque<EncoderSample> encoder_ring;
    long k = 1, e = 0, nth = 0;
    bool froze = false;
    std::optional<Recorder> recorder;
    if (!record_prefix.empty()) {
      recorder.emplace(kRecording, record_prefix, nav_.settings(), kT0Ns);
      recorder->start();
    }
    std::uint64_t pushed = 0;  // records handed to the recorder
    TableStatus last_table;
    const auto push_imu = [&](const ImuSample& s) {
      if (imu_ring.size() < imu_capacity) imu_ring.push_back(s);  // a full SPSC ring refuses the newest
    };
    const auto push_encoder = [&](const EncoderSample& s) {
      if (encoder_ring.size() < encoder_capacity) encoder_ring.push_back(s);
    };
    for (double t = tick; t <= duration_s; t += tick) {
      const bool frozen = fault.kind == FaultKind::kFreeze && inside(t);
      if (frozen) {
        froze = true;
        continue;  // nobody runs
      }
      if (froze && fault.kind == FaultKind::kFreeze) {
        // The thaw: the motor loop skips the periods it missed, to now.
        while (static_cast<double>(e + 1) * de <= t) ++e;
        froze = false;
      }
      // The motor thread: encoder samples due by now.
      for (; static_cast<double>(e) * de <= t; ++e) {
        const double t_enc = static_cast<double>(e) * de;
        if (fault.kind == FaultKind::kEncoderGap && inside(t_enc)) continue;
        // Quantised as the daemon's SimTable reads them (motor.encoder_resolution_deg).
        push_encoder({ns(t_enc), sensors::quantise_table(rig_.at(t_enc - cfg_.sim.encoder_delay_s).table.angles,
                                                         cfg_.motor.encoder_resolution_deg)});
      }
      // The IMU thread: samples due by now (old stamps caught up after a freeze).
      for (; static_cast<double>(k) * dt <= t; ++k) {
        const double t1 = static_cast<double>(k) * dt;
        const sensors::IdealImu ideal = rig_.ideal_imu(t1 - dt, t1);
        ImuSample s{ns(t1), gyro_.apply(ideal.gyro_rad_s, dt), accel_.apply(ideal.accel_m_s2, dt)};
        if (fault.kind == FaultKind::kImuGap && inside(t1)) continue;
        if (fault.kind == FaultKind::kClockJump && t1 >= fault_at_s) s.t_ns += std::llround(fault.length_s * 1e9);
        const bool every_fifth = inside(t1) && ++nth % 5 == 0;
        if (fault.kind == FaultKind::kDrop && every_fifth) continue;
        push_imu(s);
        if (fault.kind == FaultKind::kDuplicate && every_fifth) push_imu(s);
      }
      if (fault.kind == FaultKind::kStarve && inside(t)) continue;  // the estimator gets no CPU
      // The estimator thread: one estimator_step over what the rings hold.
      TableStatus table;
      table.rotation_active = t < stop_table_at_s_;
      table.cycles_completed = static_cast<std::uint32_t>(std::min(t, stop_table_at_s_) / seq_.cycle_s());
      table.commanded = commanded_segment(plan_, seq_, t, kT0Ns);
      // As the daemon's estimator thread records a pass (daemon/daemon.cpp).
      const bool table_changed = table != last_table;
      last_table = table;
      PassRecorder rec(recorder ? &*recorder : nullptr, ns(t), table, table_changed);
      estimator_step(
          nav_, table,
          [&](EncoderSample& s) {
            if (encoder_ring.empty()) return false;
            s = encoder_ring.front();
            encoder_ring.pop_front();
            return rec.consumed(s);
          },
          [&](ImuSample& s) {
            if (imu_ring.empty()) return false;
            s = imu_ring.front();
            imu_ring.pop_front();
            return rec.consumed(s);
          },
          [](const ImuSample&, bool) {},
          [&](const NavOutput& out) {
            judge(out, fault_at_s, o, last_not_navigating_s);
            rec.produced(out);
          });
      // The test runs far faster than real time; the daemon's recorder
      // drains every 20 ms. Wait for it rather than overflow its ring (a
      // loss would be marked in the log and fail the replay check).
      if (recorder) {
        pushed = rec.pushed() + pushed;
        while (pushed > recorder->written() + kRecording.ring_capacity / 2)
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    }
    if (recorder) {
      recorder->stop();
      o.replayed = true;
      record::LogReader reader(record::log_files(record_prefix));
      Outcome again;
      double unused = -1.0;
      o.replay = record::replay_log(reader, std::nullopt, [&](const NavOutput& replayed, const NavOutput*) {
        judge(replayed, fault_at_s, again, unused);
      });
      o.replay_violations = again.violations;
    }
    o.recovery_s = std::max(0.0, last_not_navigating_s - fault_end_s);
    o.realignments = nav_.counters().realignments;
    o.gaps = nav_.counters().gaps;
    o.clock_jumps = nav_.counters().clock_jumps;
    o.table_unknown = nav_.counters().table_unknown;
    return o;
  }

 private:
  static std::int64_t ns(double t_s) { return kT0Ns + std::llround(t_s * 1e9); }

  // The table runs the scheme until stop_table_at_s (chosen at a dwell), then holds.
  motor::GimbalState table_at(double t_s) const {
    if (t_s < stop_table_at_s_) return seq_.at(t_s);
    motor::GimbalState held = seq_.at(stop_table_at_s_);
    held.outer_z_rate_rad_s = held.inner_y_rate_rad_s = 0.0;
    held.outer_z_accel_rad_s2 = held.inner_y_accel_rad_s2 = 0.0;
    return held;
  }

  void judge(const NavOutput& out, double fault_at_s, Outcome& o, double& last_not_navigating_s) const {
    ++o.records;
    const double t_s = static_cast<double>(out.t_ns - kT0Ns) * 1e-9;
    const Attitude truth = attitude_from_dcm(rig_.at(t_s).C_d_n);
    const double err[3] = {out.pitch_deg - truth.pitch_deg, out.roll_deg - truth.roll_deg,
                           wrap_deg_180(out.heading_deg - truth.heading_deg)};
    o.final_error_deg = std::max({std::abs(err[0]), std::abs(err[1]), std::abs(err[2])});
    o.final_sigma_deg = std::max({out.sigma_deg[0], out.sigma_deg[1], out.sigma_deg[2]});
    o.final_state = out.state;
    if (out.state != NavState::kNavigating) {
      if (t_s >= fault_at_s) last_not_navigating_s = t_s;
      return;  // not marked valid
    }
    ++o.judged;
    bool bad = false;
    for (std::size_t a = 0; a < 3; ++a) {
      const double ratio = std::abs(err[a]) / (3.0 * out.sigma_deg[a]);
      o.worst_ratio = std::max(o.worst_ratio, ratio);
      bad = bad || !(ratio <= 1.0);
    }
    if (bad && o.violations < 5)  // the first few, to find the cause
      std::printf(
          "[ violation ] t %.3f s: error %.3f %.3f %.3f deg, sigma %.5f %.5f %.5f deg, flags aligned %d "
          "table_unknown %d heading_known %d\n",
          t_s, err[0], err[1], err[2], out.sigma_deg[0], out.sigma_deg[1], out.sigma_deg[2], out.flags.aligned,
          out.flags.table_unknown, out.flags.heading_known);
    if (bad) ++o.violations;
  }

  DaemonConfig cfg_;
  motor::Sequencer seq_;
  double stop_table_at_s_;
  PlanPair plan_;  // the motor thread's plan: the table as it runs
  sensors::SimRig rig_;
  sensors::TriadErrorModel gyro_, accel_;
  Navigator nav_;
};

// Start times for a phase, from the scheme: half-way through levelling,
// after the first navigating step at rest or at the peak rate of a turn.
double fault_start_s(const motor::Sequencer& seq, Phase p) {
  const double cycle_s = seq.cycle_s();
  if (p == Phase::kLevelling) return 0.5 * cycle_s;
  double best_t = cycle_s, best_rate = p == Phase::kTurn ? -1.0 : 1e9;
  for (double t = cycle_s + 0.3 * kStepS; t < cycle_s + 2.3 * kStepS; t += 0.01) {
    const motor::GimbalState g = seq.at(t);
    const double rate = std::abs(g.outer_z_rate_rad_s) + std::abs(g.inner_y_rate_rad_s);
    if (p == Phase::kTurn ? rate > best_rate : rate < best_rate) best_rate = rate, best_t = t;
  }
  return best_t;
}

struct Row {
  std::string text;
  Outcome o;
  std::uint64_t expected_realignments;
};

// Levelling again is for what cannot be carried across, and only that: a
// freeze or starvation beyond what the IMU ring holds (the samples are
// lost), an IMU gap beyond max_bridge_s. While levelling, a gap starts the
// window over instead, which is not a realignment.
std::uint64_t expected_realignments(const DaemonConfig& cfg, FaultKind kind, Phase phase, double length_s) {
  if (phase == Phase::kLevelling) return 0;
  const double ring_s = cfg.rings.imu_capacity / cfg.imu.rate_hz;
  switch (kind) {
    case FaultKind::kFreeze:
    case FaultKind::kStarve:
      return length_s > ring_s ? 1 : 0;
    case FaultKind::kImuGap:
      return length_s > cfg.estimator.nav.max_bridge_s ? 1 : 0;
    default:
      return 0;
  }
}

// One fault kind across its lengths, every phase and both filters.
void run_kind(FaultKind kind, const std::vector<double>& lengths) {
  std::vector<Row> rows;
  for (const FilterKind filter : {FilterKind::kEkf, FilterKind::kPaper})
    for (const Phase phase : {Phase::kLevelling, Phase::kDwell, Phase::kTurn, Phase::kTableStopped})
      for (const double length : lengths) {
        const DaemonConfig cfg = rig_config(filter);
        const motor::Sequencer seq(rotary_scheme(cfg.motor));
        const double cycle_s = seq.cycle_s();
        // Table stopped: at the dwell after cycle 1's first step, 5 s before the fault.
        const double stop_at = phase == Phase::kTableStopped ? fault_start_s(seq, Phase::kDwell) : 1e9;
        const double at = phase == Phase::kTableStopped ? stop_at + 5.0 : fault_start_s(seq, phase);
        const double lasting = kind == FaultKind::kClockJump ? 0.0 : length;
        // Room to level again (one cycle) and navigate a cycle after it.
        const double duration = at + lasting + 2.0 * cycle_s + 5.0;
        Harness h(cfg, stop_at);
        // The daemon's default filter is recorded and replayed.
        rotahrs::testing::TempTree logs;
        const Outcome o = h.run({kind, length}, at, duration, filter == FilterKind::kEkf ? logs.root() / "matrix" : "");
        char text[256];
        std::snprintf(text, sizeof text, "%-5s %-13s %-7s %6.1f s  at %6.1f s", to_string(filter), name(phase),
                      name(kind), length, at);
        rows.push_back({text, o, expected_realignments(cfg, kind, phase, length)});
      }
  std::printf(
      "[ matrix ] filter phase         fault    length   start      records   valid  violations  "
      "worst|e|/3s  recovery  realign  final err/sigma  replayed identical\n");
  for (const Row& r : rows) {
    const Outcome& o = r.o;
    std::printf("[ matrix ] %s  %7llu %7llu  %10llu  %10.3f  %6.1f s  %7llu  %.3f/%.2f deg %s  %s\n", r.text.c_str(),
                static_cast<unsigned long long>(o.records), static_cast<unsigned long long>(o.judged),
                static_cast<unsigned long long>(o.violations), o.worst_ratio, o.recovery_s,
                static_cast<unsigned long long>(o.realignments), o.final_error_deg, o.final_sigma_deg,
                to_string(o.final_state), o.replayed ? std::to_string(o.replay.identical).c_str() : "-");
    SCOPED_TRACE(r.text);
    EXPECT_GT(o.judged, 0u);
    EXPECT_EQ(o.violations, 0u) << "worst |error| / 3 sigma " << o.worst_ratio;
    EXPECT_EQ(o.final_state, NavState::kNavigating) << "navigating again by the end";
    EXPECT_EQ(o.realignments, r.expected_realignments);
    // And right again: the last record within 3 sigma (the heading kept is
    // the last one measured with the table known, or the source's).
    EXPECT_LE(o.final_error_deg, 3.0 * o.final_sigma_deg);
    if (o.replayed) {
      // The log replays bit for bit, every record, nothing lost or skipped,
      // and the replayed records are as honest.
      EXPECT_TRUE(o.replay.clean()) << o.replay.mismatches << " mismatches, " << o.replay.recorder_losses
                                    << " recorder losses, " << o.replay.issue_count << " log issues";
      EXPECT_EQ(o.replay.replayed_outputs, o.records);
      EXPECT_EQ(o.replay_violations, 0u);
    }
  }
}

const std::vector<double> kLengths = {0.5, 1.0, 3.0, 10.0, 30.0};

}  // namespace

TEST(FaultMatrix, NoFaultIsTheBaseline) { run_kind(FaultKind::kNone, {0.0}); }
TEST(FaultMatrix, ProcessFreeze) { run_kind(FaultKind::kFreeze, kLengths); }
TEST(FaultMatrix, EstimatorStarvedOfCpu) { run_kind(FaultKind::kStarve, kLengths); }
TEST(FaultMatrix, ImuGap) { run_kind(FaultKind::kImuGap, kLengths); }
TEST(FaultMatrix, EncoderGap) { run_kind(FaultKind::kEncoderGap, kLengths); }
TEST(FaultMatrix, ImuClockJumpsForwardAndBack) { run_kind(FaultKind::kClockJump, {0.5, 5.0, -0.5, -5.0}); }
TEST(FaultMatrix, DroppedImuSamples) { run_kind(FaultKind::kDrop, {10.0}); }
TEST(FaultMatrix, DuplicatedImuSamples) { run_kind(FaultKind::kDuplicate, {10.0}); }
