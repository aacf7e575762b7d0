// The daemon under load: the simulated rig in real time while busy threads
// compete for the CPUs. Reports latency from IMU sample timestamp to record
// published (p50, p99, max), deadline misses of each loop, ring overflows and CPU.
// (The navigator's cost per sample is in bench_estimator.)
//
// BM_RealtimePath: the IMU stamp -> shared-memory snapshot latency at an IMU
// rate and a scheduling class, beside cyclictest (rt-tests) run right after
// it at the same rate and priority: the kernel's own wake-up latency on this
// machine, the floor under the daemon's. Each run lasts
// ROTAHRS_BENCH_SECONDS (default 20) s; ROTAHRS_BENCH_IMU_PPM puts the IMU
// on a crystal of its own (issue 15: no phase walk).
// Run: build/release/bench/bench_daemon [--benchmark_filter=RealtimePath]
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "daemon/snapshot_sink.hpp"
#include "estimator/navigator.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

namespace {

double bench_seconds() {
  const char* v = std::getenv("ROTAHRS_BENCH_SECONDS");
  const double s = v != nullptr ? std::atof(v) : 0.0;
  return s > 0.0 ? s : 20.0;
}

// ROTAHRS_BENCH_IMU_PPM: the simulated IMU's crystal against CLOCK_MONOTONIC
// (sim.imu_clock_ppm), as an IIO device's; default 0.
double bench_imu_ppm() {
  const char* v = std::getenv("ROTAHRS_BENCH_IMU_PPM");
  return v != nullptr ? std::atof(v) : 0.0;
}

std::string bench_state_dir() { return (std::filesystem::temp_directory_path() / "rotahrsd-bench").string(); }

// Latency quantiles of a cyclictest run, us; ok false when it could not run.
struct CyclictestResult {
  bool ok = false;
  double p50_us = 0.0, p99_us = 0.0, p999_us = 0.0, max_us = 0.0;
  std::uint64_t samples = 0, overflows = 0;
};

// cyclictest -h prints one "<us> <count>" line per microsecond below the
// histogram's limit and the overflows and the exact max as "# ..." lines.
CyclictestResult parse_cyclictest_histogram(std::FILE* in) {
  CyclictestResult r;
  std::vector<std::uint64_t> counts;
  char* line = nullptr;  // whole lines: the overflow list is one long "# Thread 0: ..." line
  std::size_t capacity = 0;
  while (::getline(&line, &capacity, in) >= 0) {
    unsigned long long us = 0, n = 0;
    if (line[0] != '#' && std::sscanf(line, "%llu %llu", &us, &n) == 2) {
      if (counts.size() <= us) counts.resize(us + 1, 0);
      counts[us] += n;
    } else if (std::sscanf(line, "# Max Latencies: %llu", &n) == 1) {
      r.max_us = static_cast<double>(n);
      r.ok = true;
    } else if (std::sscanf(line, "# Histogram Overflows: %llu", &n) == 1) {
      r.overflows = n;
    }
  }
  std::free(line);
  for (const std::uint64_t n : counts) r.samples += n;
  r.samples += r.overflows;
  const auto quantile = [&](double q) {
    const auto target = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(r.samples)));
    std::uint64_t seen = 0;
    for (std::size_t us = 0; us < counts.size(); ++us)
      if ((seen += counts[us]) >= target) return static_cast<double>(us);
    return r.max_us;  // among the overflows: at most the max
  };
  r.p50_us = quantile(0.5), r.p99_us = quantile(0.99), r.p999_us = quantile(0.999);
  r.ok = r.ok && r.samples > 0;
  return r;
}

// One thread at rate_hz, SCHED_FIFO priority (0: ordinary), for seconds;
// killed if it outlives them by 10 s. --laptop: cyclictest would otherwise
// hold /dev/cpu_dma_latency at 0 for the run, which the daemon does not.
CyclictestResult run_cyclictest(double rate_hz, int priority, bool lock_memory, double seconds) {
  std::ostringstream cmd;
  cmd << "timeout --kill-after=5 " << std::llround(seconds + 10.0) << " cyclictest -q --laptop -t 1 -h 100000"
      << " -i " << std::llround(1e6 / rate_hz) << " -D " << std::llround(seconds)
      << (priority > 0 ? " --policy=fifo -p " + std::to_string(priority) : std::string(" --policy=other -p 0"))
      << (lock_memory ? " -m" : "") << " 2>/dev/null";
  std::FILE* p = ::popen(cmd.str().c_str(), "r");
  if (p == nullptr) return {};
  CyclictestResult r = parse_cyclictest_histogram(p);
  if (::pclose(p) != 0) r.ok = false;
  return r;
}

DaemonConfig realtime_path_config(double rate_hz, bool fifo, bool follow_imu, int cpu, const std::string& shm_name,
                                  double seconds) {
  std::ostringstream t;
  // The priorities are the daemon's defaults (docs/daemon.md); 0 is ordinary scheduling.
  t << "[daemon]\nlock_memory = " << (fifo ? "true" : "false") << "\n"
    << "[imu]\nrate_hz = " << rate_hz << "\npriority = " << (fifo ? 80 : 0) << "\ncpu = " << cpu << "\n"
    << "[motor]\nrate_hz = " << rate_hz << "\npriority = " << (fifo ? 70 : 0) << "\ncpu = " << cpu
    << "\nfollow_imu = " << (follow_imu ? "true" : "false") << "\n"
    << "[estimator]\npoll_rate_hz = " << rate_hz << "\npriority = " << (fifo ? 60 : 0) << "\ncpu = " << cpu
    << "\nlevel_mode = \"static\"\nstatic_level_s = 1.0\n"
    << "[outputs]\nshm_name = \"" << shm_name << "\"\n";
  DaemonConfig cfg = parse_config(t.str(), "bench");
  cfg.daemon.state_dir = bench_state_dir();
  cfg.daemon.status_interval_s = 3600.0;
  cfg.daemon.run_for_s = seconds;
  cfg.sim.imu_clock_ppm = bench_imu_ppm();
  return cfg;
}

}  // namespace

// One run of the daemon for `seconds`, with `load_threads` spinning threads.
static void BM_DaemonUnderLoad(benchmark::State& state) {
  const auto load_threads = static_cast<int>(state.range(0));
  const double seconds = bench_seconds();
  RunSummary sum;
  DaemonStatus st;
  for (auto _ : state) {
    DaemonConfig cfg = parse_config(
        "[daemon]\nlock_memory = false\n[estimator]\nlevel_mode = \"static\"\nstatic_level_s = 1.0\n", "bench");
    cfg.daemon.state_dir = bench_state_dir();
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
  state.counters["lat_p50_us"] = sum.to_snapshot.p50_us;
  state.counters["lat_p99_us"] = sum.to_snapshot.p99_us;
  state.counters["lat_max_us"] = sum.to_snapshot.max_us;
  state.counters["miss_imu"] = static_cast<double>(st.counters.imu_deadline_misses);
  state.counters["miss_motor"] = static_cast<double>(st.counters.motor_deadline_misses);
  state.counters["miss_est"] = static_cast<double>(st.counters.estimator_deadline_misses);
  state.counters["overflows"] =
      static_cast<double>(st.counters.imu_ring_overflows + st.counters.encoder_ring_overflows +
                          st.counters.output_ring_overflows + st.counters.event_ring_overflows);
  state.counters["cpu_pct"] = sum.cpu_percent;  // includes the load threads when loaded
}
BENCHMARK(BM_DaemonUnderLoad)->Arg(0)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// Args: IMU (and motor, estimator) rate in Hz; 1 = SCHED_FIFO at the daemon's
// default priorities, 0 = ordinary scheduling; motor.follow_imu (1, the
// default; 0 to see what it saves); the CPU the three real-time threads are
// pinned to, -1 = any (on one CPU the estimator's wake-up is a context
// switch, not a cross-CPU interrupt). cyclictest runs at the IMU thread's rate
// and priority: the first wake-up of the daemon's chain.
static void BM_RealtimePath(benchmark::State& state) {
  const auto rate_hz = static_cast<double>(state.range(0));
  const bool fifo = state.range(1) != 0;
  const bool follow_imu = state.range(2) != 0;
  const auto cpu = static_cast<int>(state.range(3));
  const double seconds = bench_seconds();
  const std::string shm_name = "rotahrs-bench-" + std::to_string(::getpid());
  RunSummary sum;
  DaemonStatus st;
  CyclictestResult ct;
  for (auto _ : state) {
    Daemon d(realtime_path_config(rate_hz, fifo, follow_imu, cpu, shm_name, seconds));
    d.add_realtime_sink(std::make_unique<SnapshotSink>(ipc::WriterOptions{shm_name, 0600, ""}));
    if (const std::string err = d.start(); !err.empty()) {
      state.SkipWithError(err.c_str());
      return;
    }
    d.join();
    sum = d.summary();
    st = d.status();
    ct = run_cyclictest(rate_hz, fifo ? 80 : 0, fifo, seconds);
  }
  ipc::SnapshotWriter::remove(shm_name);
  state.counters["lat_p50_us"] = sum.to_snapshot.p50_us;
  state.counters["lat_p99_us"] = sum.to_snapshot.p99_us;
  state.counters["lat_p999_us"] = sum.to_snapshot.p999_us;
  state.counters["lat_max_us"] = sum.to_snapshot.max_us;
  state.counters["records"] = static_cast<double>(sum.to_snapshot.samples);
  state.counters["realtime"] = st.flags.realtime ? 1.0 : 0.0;  // 0: SCHED_FIFO or mlockall refused
  state.counters["miss_est"] = static_cast<double>(st.counters.estimator_deadline_misses);
  state.counters["cpu_pct"] = sum.cpu_percent;
  state.counters["imu_ppm"] = bench_imu_ppm();
  // Nothing lost: samples the estimator never saw, records no sink got.
  state.counters["lost"] = static_cast<double>(st.counters.imu_ring_overflows + st.counters.encoder_ring_overflows +
                                               st.counters.output_ring_overflows + st.counters.event_ring_overflows);
  state.counters["gaps"] = static_cast<double>(st.last.counters.gaps);
  // -1: cyclictest missing or failed (scripts/deps.sh installs rt-tests).
  state.counters["ct_p50_us"] = ct.ok ? ct.p50_us : -1.0;
  state.counters["ct_p99_us"] = ct.ok ? ct.p99_us : -1.0;
  state.counters["ct_p999_us"] = ct.ok ? ct.p999_us : -1.0;
  state.counters["ct_max_us"] = ct.ok ? ct.max_us : -1.0;
  state.counters["ct_samples"] = static_cast<double>(ct.samples);
}
BENCHMARK(BM_RealtimePath)
    ->ArgNames({"rate_hz", "fifo", "follow_imu", "cpu"})
    ->Args({200, 0, 1, -1})
    ->Args({200, 1, 1, -1})
    ->Args({200, 1, 1, 1})
    ->Args({1000, 0, 1, -1})
    ->Args({1000, 1, 1, -1})
    ->Args({1000, 1, 1, 1})
    ->Args({1000, 1, 0, -1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

BENCHMARK_MAIN();
