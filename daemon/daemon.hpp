#pragma once
// rotahrsd as a class: the threads, the rings between them, the lifecycle
// state machine and the shutdown sequence. main.cpp adds signals and
// systemd; the tests and the benchmark run it in-process.
//
// Threads: IMU (samples -> imu ring), motor (scheme, encoders -> encoder
// ring), estimator (rings -> Navigator -> output ring), and the non-real-time
// housekeeping/publisher thread (events -> log, outputs -> sinks, state
// machine, sd_notify, watchdog, state file).
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "daemon/rings.hpp"
#include "daemon/rt.hpp"

namespace rotahrs::daemon {

struct Transition {
  double t_s = 0.0;
  DaemonState from, to;
};

// Figures of a run, for the benchmark and the exit log.
struct RunSummary {
  double latency_p50_us = 0.0, latency_p99_us = 0.0, latency_max_us = 0.0;  // IMU stamp -> record ready
  std::uint64_t latency_samples = 0;
  double max_late_us_imu = 0.0, max_late_us_motor = 0.0, max_late_us_estimator = 0.0;
  double cpu_percent = 0.0;             // of one core, over the run (getrusage)
  double max_error_deg[3] = {0, 0, 0};  // vs the simulator's truth while navigating (pitch, roll, heading)
  double final_error_deg[3] = {0, 0, 0};
};

// The lifecycle: a pure function of the current state and what the threads report.
struct LifecycleInputs {
  NavState nav = NavState::kWaiting;
  bool imu_stale = false, rotation_stopped = false, stop_requested = false, parked = false, park_timed_out = false;
  bool park_commanded = false;  // a park command holds the table (until resume)
  bool calibrating = false;     // the calibration procedure runs or its result is pending
};

// A command the daemon acts on, already validated (ipc::validate_command
// against the published state): the DDS sink posts it, housekeeping applies it.
struct DaemonCommand {
  enum class Kind : std::uint8_t { kSetHeading, kCalibrate, kPark, kResume };
  Kind kind = Kind::kPark;
  double heading_deg = 0.0;  // kSetHeading, compass deg in [0, 360)
};
DaemonState next_state(DaemonState current, const LifecycleInputs& in);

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
  // Thread-safe, never called from a real-time thread (takes a mutex): the
  // command is applied on the housekeeping thread's next period.
  void post_command(const DaemonCommand& command);
  // Counts a command's verdict for the status; a rejection's reason becomes the status detail.
  void record_command_verdict(bool accepted, const std::string& reason);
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

  DaemonConfig cfg_;
  std::string state_dir_;
  std::unique_ptr<Impl> impl_;
  std::vector<std::unique_ptr<OutputSink>> sinks_;
  std::vector<std::unique_ptr<RealtimeSink>> rt_sinks_;
  std::atomic<bool> stop_threads_{false}, stop_requested_{false}, reopen_logs_{false}, finished_{false};
  std::atomic<const char*> stop_reason_{"?"};
  int exit_code_ = 0;
  std::vector<std::thread> threads_;

  void apply_commands(DaemonStatus& st);
  void calibration_housekeeping(DaemonStatus& st, std::int64_t now_ns);

  std::mutex command_mutex_;  // posters (DDS sink, tests) -> housekeeping
  std::vector<DaemonCommand> commands_;
  std::uint64_t commands_accepted_ = 0, commands_rejected_ = 0;  // under command_mutex_
  std::string command_detail_;                                   // under command_mutex_
  bool park_commanded_ = false;                                  // housekeeping only
  bool calibrating_ = false;                                     // housekeeping only
  std::int64_t calibration_left_ns_ = -1;                        // when the motor left the procedure, -1 while in it

  mutable std::mutex status_mutex_;  // housekeeping writes, anyone reads
  DaemonStatus status_;
  std::vector<Transition> transitions_;
};

}  // namespace rotahrs::daemon
