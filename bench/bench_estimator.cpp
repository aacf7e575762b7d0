// Estimator cost per sample, side by side in one run: the floor quaternion
// update, the strapdown update, and the whole Navigator pipeline (validation,
// encoder interpolation, strapdown, outputs) that the daemon, replay and the
// simulator all run; and the wall time of the paper's 100-run x 3600 s x
// 100 Hz Monte Carlo through it. Targets (docs/performance.md): strapdown
// <= 60 ns, Navigator <= 150 ns beyond the strapdown, Monte Carlo <= 10 s on
// 2 cores.
#include <benchmark/benchmark.h>

#include <vector>

#include "estimator/ahrs.hpp"
#include "estimator/estimator_step.hpp"
#include "estimator/strapdown.hpp"
#include "motor/scheme.hpp"
#include "sim/study.hpp"

using namespace rotahrs;

// Floor for comparison in the same run: the cheapest usable quaternion
// update (first order, no coning, no Earth rate), about what a small AHRS
// library's gyro integration costs.
static void BM_FloorFirstOrderQuaternion(benchmark::State& state) {
  Quat q = Quat::Identity();
  Vec3 w(0.01, 0.78, -0.02);
  for (auto _ : state) {
    const Vec3 h = w * 0.005;
    q = q * Quat(1.0, h.x(), h.y(), h.z());
    q.normalize();
    w.x() = -w.x();
    benchmark::DoNotOptimize(q);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FloorFirstOrderQuaternion);

static void BM_StrapdownUpdate(benchmark::State& state) {
  Strapdown sd(StrapdownSettings{});
  sd.reset(Quat::Identity());
  // A table step's worth of distinct rates so the work is not hoisted.
  Vec3 w(0.01, 0.78, -0.02);
  for (auto _ : state) {
    sd.update(w, 0.01);
    w.x() = -w.x();
    benchmark::DoNotOptimize(sd.q_b_n());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_StrapdownUpdate);

// Update plus the vehicle attitude output (table removal and Euler angles),
// what the daemon does for every published sample.
static void BM_UpdateAndVehicleAttitude(benchmark::State& state) {
  Ahrs ahrs(AhrsSettings{});
  ahrs.set_vehicle_attitude(Mat3::Identity(), {});
  Vec3 w(0.01, 0.78, -0.02);
  TableAngles table{0.3, 1.2};
  for (auto _ : state) {
    ahrs.update(w, 0.01);
    table.inner_y_rad += 1e-3;
    benchmark::DoNotOptimize(ahrs.vehicle_attitude(table));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_UpdateAndVehicleAttitude);

// The Navigator per IMU sample at 200 Hz with the table turning through the
// scheme (encoder angles from the raised-cosine profile, one encoder sample
// per IMU sample, as on the simulated rig). Arg: output decimation (1: a full
// record every sample, as the daemon; 100: the simulator's 1 s interval),
// whether online gyro calibration runs, and the filter (0: paper, 1: ekf;
// the fixed specific force is mostly refused by its gates, so the Joseph
// update is timed only in the windows it accepts).
static void BM_NavigatorPerImuSample(benchmark::State& state) {
  NavigatorSettings s;
  s.initial_attitude = InitialAttitude::kGiven;
  s.output_decimation = static_cast<int>(state.range(0));
  s.gyro_cal = state.range(1) != 0;
  s.filter = state.range(2) != 0 ? FilterKind::kEkf : FilterKind::kPaper;
  s.table_tracking_deg = 0.0;  // as the daemon's simulated rig: told the commanded segment each pass
  Navigator nav(s);
  // One cycle of the scheme, computed before timing: the profile is the
  // table's cost, not the estimator's.
  const motor::Sequencer seq(motor::RotaryScheme::paper16());
  constexpr std::int64_t kDtNs = 5'000'000;
  constexpr std::size_t kPerCycle = 128'000'000'000 / kDtNs;
  std::vector<motor::GimbalState> table(kPerCycle);
  for (std::size_t k = 0; k < kPerCycle; ++k) table[k] = seq.at(static_cast<double>((k + 1) * kDtNs) * 1e-9);
  std::int64_t t_ns = 0;
  std::size_t k = 0;
  std::uint32_t cycles = 0;
  const Vec3 accel(0.1, 0.2, 9.8);
  Vec3 gyro(0.01, -0.02, 0.3);
  std::uint64_t records = 0;
  for (auto _ : state) {
    t_ns += kDtNs;
    const motor::GimbalState& g = table[k];
    if (++k == kPerCycle) k = 0, ++cycles;
    gyro.z() = g.outer_z_rate_rad_s;
    gyro.y() = g.inner_y_rate_rad_s;
    bool enc = false, imu = false;
    estimator_step(
        nav, TableStatus{true, cycles, seq.segment(static_cast<double>(t_ns) * 1e-9, 0)},
        [&](EncoderSample& e) {
          return !enc && (e = {t_ns, g.angles}, enc = true);
        },
        [&](ImuSample& x) {
          return !imu && (x = {t_ns, gyro, accel}, imu = true);
        },
        [](const ImuSample&, bool) {},
        [&](const NavOutput& o) {
          benchmark::DoNotOptimize(o);
          ++records;
        });
  }
  state.counters["records"] = static_cast<double>(records);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NavigatorPerImuSample)
    ->Args({1, 0, 0})
    ->Args({1, 0, 1})
    ->Args({1, 1, 0})
    ->Args({1, 1, 1})
    ->Args({100, 0, 0})
    ->Args({100, 0, 1});

static void BM_PaperNoiseMonteCarlo(benchmark::State& state) {
  const sim::Scenario sc = sim::load_scenario("paper-noise", sim::default_scenario_dir());
  sim::RunOptions opt;
  opt.jobs = static_cast<int>(state.range(0));
  double truth_s = 0.0, runs_s = 0.0;
  for (auto _ : state) {
    const sim::StudyResult r = sim::run_study(sc, opt);
    truth_s = r.truth_s;
    runs_s = r.runs_s;
    benchmark::DoNotOptimize(r.modes.size());
  }
  state.counters["runs"] = sc.runs;
  state.counters["truth_s"] = truth_s;
  state.counters["runs_s"] = runs_s;
  // Samples the estimator processed per second of wall time, all runs.
  state.counters["samples_per_s"] = benchmark::Counter(
      static_cast<double>(sc.runs) * sc.duration_s * sc.sample_rate_hz * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PaperNoiseMonteCarlo)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

BENCHMARK_MAIN();
