// rotahrsd: the rotating-IMU AHRS daemon. Without --config it runs the
// simulated rig with the built-in defaults, so it runs on any machine.
#include <signal.h>

#include <cstdio>
#include <iostream>
#include <utility>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "daemon/dds_sink.hpp"
#include "daemon/logging.hpp"
#include "daemon/nmea_sink.hpp"
#include "daemon/snapshot_sink.hpp"

using namespace rotahrs::daemon;

namespace {

constexpr int kExitConfig = 2;
constexpr int kExitStart = 1;

void print_keys() {
  std::cout << "| key | type | unit | default | range | meaning |\n| --- | --- | --- | --- | --- | --- |\n";
  for (const KeyDoc& k : config_keys())
    std::cout << "| `" << k.key << "` | " << k.type << " | " << k.unit << " | " << k.default_value << " | " << k.range
              << " | " << k.help << " |\n";
}

void print_bench(const RunSummary& s, const DaemonStatus& st) {
  const DaemonCounters& c = st.counters;
  std::printf("bench: run %.1f s, %llu IMU samples, %llu records\n", st.uptime_s,
              static_cast<unsigned long long>(c.imu_samples), static_cast<unsigned long long>(c.outputs));
  std::printf(
      "bench: latency IMU stamp -> snapshot published: p50 %.1f us, p99 %.1f us, p99.9 %.1f us, max %.1f us (%llu "
      "samples)\n",
      s.to_snapshot.p50_us, s.to_snapshot.p99_us, s.to_snapshot.p999_us, s.to_snapshot.max_us,
      static_cast<unsigned long long>(s.to_snapshot.samples));
  std::printf(
      "bench: latency IMU stamp -> DDS written / NMEA sent: p50 %.1f us, p99 %.1f us, p99.9 %.1f us, max %.1f us "
      "(%llu samples)\n",
      s.to_sinks.p50_us, s.to_sinks.p99_us, s.to_sinks.p999_us, s.to_sinks.max_us,
      static_cast<unsigned long long>(s.to_sinks.samples));
  std::printf(
      "bench: deadline misses: imu %llu, motor %llu, estimator %llu; worst wake-up lateness %.0f / %.0f / %.0f us\n",
      static_cast<unsigned long long>(c.imu_deadline_misses), static_cast<unsigned long long>(c.motor_deadline_misses),
      static_cast<unsigned long long>(c.estimator_deadline_misses), s.max_late_us_imu, s.max_late_us_motor,
      s.max_late_us_estimator);
  std::printf("bench: ring overflows: imu %llu, encoder %llu, output %llu, event %llu\n",
              static_cast<unsigned long long>(c.imu_ring_overflows),
              static_cast<unsigned long long>(c.encoder_ring_overflows),
              static_cast<unsigned long long>(c.output_ring_overflows),
              static_cast<unsigned long long>(c.event_ring_overflows));
  std::printf("bench: CPU %.2f %% of one core\n", s.cpu_percent);
  std::printf("bench: max |error| vs sim truth: pitch %.3f, roll %.3f, heading %.3f deg; final %+.3f %+.3f %+.3f deg\n",
              s.max_error_deg[0], s.max_error_deg[1], s.max_error_deg[2], s.final_error_deg[0], s.final_error_deg[1],
              s.final_error_deg[2]);
}

// The snapshot (estimator thread), DDS and NMEA (publisher thread) per
// [outputs] and [nmea]. Returns an error naming the key, or empty.
std::string add_outputs(Daemon& daemon, const DaemonConfig& cfg) {
  const OutputSettings& o = cfg.outputs;
  const NmeaSettings& nmea = cfg.nmea;
  std::uint64_t generation = 0;
  if (!o.shm_name.empty()) {
    try {
      auto sink = std::make_unique<SnapshotSink>(snapshot_writer_options(o));
      generation = sink->generation();
      spdlog::info("snapshot: /dev/shm/{} generation {}", o.shm_name, generation);
      daemon.add_realtime_sink(std::move(sink));
    } catch (const std::exception& e) {
      return std::string("outputs.shm_name/shm_mode/shm_group: ") + e.what();
    }
  }
  if (o.dds_enabled) {
    try {
      // The gyrocompass command is refused up front where the configuration cannot do it.
      daemon.add_sink(std::make_unique<DdsSink>(o, daemon.commands(), generation,
                                                gyrocompass_start_refusal(navigator_settings(cfg))));
      spdlog::info("DDS: domain {}, ROS Imu topic {}", o.dds_domain, o.ros_imu_topic);
    } catch (const std::exception& e) {
      return std::string("outputs.dds_enabled/dds_domain/ros_imu_topic: ") + e.what();
    }
  }
  if (nmea_enabled(nmea)) {
    try {
      daemon.add_sink(std::make_unique<NmeaSink>(nmea));
      spdlog::info("NMEA: talker {} at {} Hz to{}{}", nmea.talker, nmea.rate_hz,
                   nmea.udp_address.empty() ? "" : " udp " + nmea.udp_address,
                   nmea.serial_device.empty() ? "" : " serial " + nmea.serial_device);
    } catch (const std::exception& e) {
      return e.what();  // names the key
    }
  }
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  // Command line.
  CLI::App app{"rotahrsd: attitude and heading reference with a rotating IMU"};
  std::string config_path, check_path, state_dir;
  double run_for_s = -1.0;
  bool list_keys = false, bench = false;
  app.add_option("-c,--config", config_path, "TOML configuration (default: the built-in simulated rig)");
  app.add_option("--check-config", check_path, "check a configuration file and exit");
  app.add_flag("--list-keys", list_keys, "print every configuration key (markdown table) and exit");
  app.add_option("--state-dir", state_dir, "override daemon.state_dir");
  app.add_option("--run-for", run_for_s, "override daemon.run_for_s (s)");
  app.add_flag("--bench", bench, "print latency, deadline-miss, overflow, CPU and accuracy figures at exit");
  CLI11_PARSE(app, argc, argv);

  if (list_keys) {
    print_keys();
    return 0;
  }
  // Configuration: --check-config only parses and checks.
  DaemonConfig cfg;
  for (const auto& [opt, path] : {std::pair<const char*, const std::string&>{"--config", config_path},
                                  std::pair<const char*, const std::string&>{"--check-config", check_path}})
    if (app.count(opt) > 0 && path.empty()) {
      std::cerr << "rotahrsd: " << opt << " \"\": no file named (without --config: the built-in simulated rig)\n";
      return kExitConfig;
    }
  try {
    if (app.count("--check-config") > 0) {
      load_config(check_path);
      std::cout << check_path << ": configuration OK\n";
      return 0;
    }
    if (app.count("--config") > 0) cfg = load_config(config_path);
  } catch (const ConfigError& e) {
    std::cerr << "rotahrsd: " << e.what() << "\n";
    return kExitConfig;
  }
  if (!state_dir.empty()) cfg.daemon.state_dir = state_dir;
  if (run_for_s >= 0.0) cfg.daemon.run_for_s = run_for_s;

  // Logging.
  if (const std::string err = setup_logging(cfg.daemon); !err.empty()) {
    std::cerr << "rotahrsd: " << err << "\n";
    return kExitStart;
  }

  // Signals: blocked in every thread, taken synchronously here.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  if (pthread_sigmask(SIG_BLOCK, &signals, nullptr) != 0) {
    spdlog::error("cannot block signals");
    return kExitStart;
  }

  // Threads.
  Daemon daemon(cfg);
  if (const std::string err = add_outputs(daemon, cfg); !err.empty()) {
    spdlog::error("outputs: {}", err);
    return kExitStart;
  }
  if (const std::string err = daemon.start(); !err.empty()) {
    spdlog::error("start failed: {}", err);
    return kExitStart;
  }

  // Wait for a signal or the daemon's own stop.
  const timespec poll{0, 100'000'000};
  while (!daemon.finished()) {
    const int sig = sigtimedwait(&signals, nullptr, &poll);
    if (sig == SIGTERM || sig == SIGINT) daemon.request_stop(sig == SIGTERM ? "SIGTERM" : "SIGINT");
    if (sig == SIGHUP) daemon.request_log_reopen();
  }

  // Teardown.
  const int code = daemon.join();
  if (bench) print_bench(daemon.summary(), daemon.status());
  return code;
}
