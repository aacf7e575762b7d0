// Estimator update cost per sample, and the wall time of the paper's
// 100-run x 3600 s x 100 Hz Monte Carlo (issue 2 targets: <= 60 ns/sample,
// <= 10 s on 2 cores).
#include <benchmark/benchmark.h>

#include "estimator/ahrs.hpp"
#include "estimator/strapdown.hpp"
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
