#pragma once
// rotahrsd as a class: the threads, the rings between them, the lifecycle
// state machine and the shutdown sequence. main.cpp adds signals and
// systemd; the tests and the benchmark run it in-process.
//
// Threads: IMU (samples -> imu ring), motor (scheme, encoders -> encoder
// ring), estimator (rings -> Navigator -> output ring), and the non-real-time
// housekeeping/publisher thread (events -> log, outputs -> sinks, state
// machine, sd_notify, watchdog, state file). Housekeeping is a sequence of
// jobs, each in its own unit: lifecycle.hpp (state machine), command_job.hpp
// (commands), calibration_job.hpp, publishing.hpp (records and status to the
// sinks), systemd_notify.hpp.
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/command_queue.hpp"
#include "daemon/config.hpp"
#include "daemon/lifecycle.hpp"
#include "daemon/rings.hpp"
#include "daemon/rt.hpp"

namespace rotahrs::daemon {

// Quantiles of a LatencyHistogram (upper bucket edges, 1/12 octave), us; max exact.
struct LatencyFigures {
  double p50_us = 0.0, p99_us = 0.0, p999_us = 0.0, max_us = 0.0;
  std::uint64_t samples = 0;
};

// Figures of a run, for the benchmark and the exit log.
struct RunSummary {
  LatencyFigures to_snapshot;  // IMU stamp -> record published to the real-time sinks (the shared-memory snapshot)
  LatencyFigures to_sinks;     // IMU stamp -> record through the OutputSinks (DDS written, NMEA sent)
  double max_late_us_imu = 0.0, max_late_us_motor = 0.0, max_late_us_estimator = 0.0;
  double cpu_percent = 0.0;             // of one core, over the run (getrusage)
  double max_error_deg[3] = {0, 0, 0};  // vs the simulator's truth while navigating (pitch, roll, heading)
  double final_error_deg[3] = {0, 0, 0};
};

// Empty if the rings of `cfg` ([rings], and record.ring_capacity when
// recording) fit in half of available_bytes; else the refusal, naming the keys.
std::string ring_memory_error(const DaemonConfig& cfg, double available_bytes);

class Daemon {
 public:
  explicit Daemon(DaemonConfig cfg);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Before start().
  void add_sink(std::unique_ptr<OutputSink> sink);
  void add_realtime_sink(std::unique_ptr<RealtimeSink> sink);

  // Starts the threads. Returns an error text, or empty.
  std::string start();
  // Thread-safe; from the signal-handling thread.
  void request_stop(const char* reason);
  void request_log_reopen() { reopen_logs_.store(true); }
  bool finished() const { return finished_.load(); }
  // Where command sources (the DDS sink, tests) post validated commands and
  // their verdicts; thread-safe, never from a real-time thread. Applied on the
  // housekeeping thread's next period.
  CommandQueue& commands() { return commands_; }
  // Where the installation calibration is read at start and written by "calibrate".
  std::string calibration_path() const;
  // Joins all threads. 0: parked at home; 3: parking did not finish in the bound.
  int join();

  DaemonStatus status() const;
  std::vector<Transition> transitions() const;
  RunSummary summary() const;
  const std::string& state_dir() const { return state_dir_; }

 private:
  struct Impl;
  void imu_thread();
  void motor_thread();
  void estimator_thread();
  void housekeeping_thread();
  void read_realtime_status(DaemonStatus& st) const;
  void set_status(const DaemonStatus& st, const std::optional<Transition>& transition);
  void teardown(const DaemonStatus& st);

  DaemonConfig cfg_;
  std::string state_dir_;
  int lock_fd_ = -1;  // <state_dir>/rotahrsd.lock, flock(LOCK_EX) from start() to the destructor
  std::unique_ptr<Impl> impl_;
  std::vector<std::unique_ptr<OutputSink>> sinks_;
  std::vector<std::unique_ptr<RealtimeSink>> rt_sinks_;
  std::atomic<bool> stop_threads_{false}, stop_requested_{false}, reopen_logs_{false}, finished_{false};
  std::atomic<const char*> stop_reason_{"?"};
  int exit_code_ = 0;
  std::vector<std::thread> threads_;

  CommandQueue commands_;  // posters (DDS sink, tests) -> housekeeping

  mutable std::mutex status_mutex_;  // housekeeping writes, anyone reads
  DaemonStatus status_;
  std::vector<Transition> transitions_;
};

}  // namespace rotahrs::daemon
