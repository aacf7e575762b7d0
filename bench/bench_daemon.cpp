// The daemon under load: the simulated rig in real time while busy threads
// compete for the CPUs. Reports latency from IMU sample timestamp to estimate
// ready (p50, p99, max), deadline misses of each loop, ring overflows and CPU.
// (The navigator's cost per sample is in bench_estimator.) Run: build/release/bench/bench_daemon
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "estimator/navigator.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

// One run of the daemon for `seconds`, with `load_threads` spinning threads.
static void BM_DaemonUnderLoad(benchmark::State& state) {
  const auto load_threads = static_cast<int>(state.range(0));
  const double seconds = 20.0;
  RunSummary sum;
  DaemonStatus st;
  for (auto _ : state) {
    DaemonConfig cfg = parse_config(
        "[daemon]\nlock_memory = false\n[estimator]\nlevel_mode = \"static\"\nstatic_level_s = 1.0\n", "bench");
    cfg.daemon.state_dir = (std::filesystem::temp_directory_path() / "rotahrsd-bench").string();
    cfg.daemon.status_interval_s = 3600.0;
    cfg.daemon.run_for_s = seconds;
    std::atomic<bool> stop{false};
    std::vector<std::thread> load;
    for (int i = 0; i < load_threads; ++i)
      load.emplace_back([&] {
        volatile double x = 1.0;
        while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
      });
    Daemon d(cfg);
    d.start();
    d.join();
    sum = d.summary();
    st = d.status();
    stop = true;
    for (auto& t : load) t.join();
  }
  state.counters["lat_p50_us"] = sum.latency_p50_us;
  state.counters["lat_p99_us"] = sum.latency_p99_us;
  state.counters["lat_max_us"] = sum.latency_max_us;
  state.counters["miss_imu"] = static_cast<double>(st.counters.imu_deadline_misses);
  state.counters["miss_motor"] = static_cast<double>(st.counters.motor_deadline_misses);
  state.counters["miss_est"] = static_cast<double>(st.counters.estimator_deadline_misses);
  state.counters["overflows"] =
      static_cast<double>(st.counters.imu_ring_overflows + st.counters.encoder_ring_overflows +
                          st.counters.output_ring_overflows + st.counters.event_ring_overflows);
  state.counters["cpu_pct"] = sum.cpu_percent;  // includes the load threads when loaded
}
BENCHMARK(BM_DaemonUnderLoad)->Arg(0)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

BENCHMARK_MAIN();
