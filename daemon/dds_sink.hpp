#pragma once
// DDS outputs and commands, on the daemon's publisher (housekeeping) thread,
// where dds_write may serialise, allocate and block (docs/design.md sec. 13.2):
// rotahrs/attitude and the ROS 2 Imu topic at outputs.attitude_rate_hz,
// rotahrs/imu_raw at outputs.imu_raw_rate_hz (0 = off), rotahrs/status on
// every state change and at outputs.status_rate_hz, the ROS 2 diagnostics
// (daemon/diagnostics.hpp) on rt/diagnostics at 1 Hz and on every state change. Commands are taken each
// period, validated against the published state (ipc::validate_command),
// posted to the daemon's CommandQueue when accepted, and answered in every case. A DDS
// failure at run time is logged and counted, never fatal.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/command_queue.hpp"
#include "daemon/config.hpp"
#include "daemon/diagnostics.hpp"
#include "daemon/snapshot_sink.hpp"
#include "ipc/dds.hpp"

namespace rotahrs::daemon {

ipc::DdsSettings dds_settings(const OutputSettings& outputs);

// The log line of a command taken off DDS and its verdict; the client's text escaped (log_safe).
void log_command(const ipc::Command& command, const ipc::CommandVerdict& verdict);

class DdsSink : public OutputSink {
 public:
  // Creates the participant, writers and the command reader; throws
  // ipc::DdsError or std::invalid_argument (bad topic name) naming what.
  // commands: where accepted commands and every verdict go (Daemon::commands()).
  // gyrocompass_unavailable: why the configuration cannot gyrocompass
  // (gyrocompass_start_refusal), a static string; nullptr: it can.
  DdsSink(const OutputSettings& outputs, CommandQueue& commands, std::uint64_t writer_generation,
          const char* gyrocompass_unavailable = nullptr);

  void on_output(const NavOutput& out, const DaemonStatus& status) override;
  std::int64_t next_record_due_ns() const override;
  void on_state(const DaemonStatus& status) override;
  void on_tick(const DaemonStatus& status) override;
  void add_counters(DaemonCounters& counters) const override;

  std::uint64_t errors() const { return errors_; }

 private:
  void handle_commands(const DaemonStatus& status);
  void refuse_unlisted(const ipc::Command& command, rotahrs_state state);
  void publish_status(const DaemonStatus& status);
  void publish_diagnostics(const DaemonStatus& status);
  SnapshotStatus published_status(const DaemonStatus& status, bool saturated) const;
  // Runs one DDS action; a failure is logged (the first of a kind and then
  // every 100th) and counted. True when it succeeded.
  template <class F>
  bool guarded(const char* what, F&& action);

  static constexpr std::int64_t kDiagnosticsPeriodNs = 1'000'000'000;  // 1 Hz, as ROS drivers publish
  // Taken per period, dropped ones included; the rest wait a period, so no
  // flood starves the outputs. With a DDS instance per client (client_id is
  // the key), a client's backlog is at most its KEEP_LAST 16.
  static constexpr int kMaxCommandsPerTick = 64;

  OutputSettings settings_;
  CommandQueue& commands_;
  std::uint64_t writer_generation_;
  ipc::DdsNode node_;
  ipc::DdsPublisher publisher_;
  std::int64_t attitude_period_ns_, raw_period_ns_, status_period_ns_;
  std::int64_t next_attitude_ns_ = 0, next_raw_ns_ = 0, next_status_ns_ = 0,
               next_diagnostics_ns_ = 0;  // record time (attitude, raw), monotonic (status, diagnostics)
  DiagnosticsBaseline diagnostics_seen_;  // the counters of the last array
  std::uint64_t records_ = 0;
  NavOutput last_{};
  bool have_record_ = false;
  SaturationLatch saturation_;
  bool saturated_ = false;  // as of the latest record
  std::uint64_t errors_ = 0;
  TopicCounts written_;  // samples written per topic
  // outputs.command_clients, split; empty = any. And when each refused
  // client was last logged (monotonic ns): once a minute each, bounded.
  std::vector<std::string> allowed_clients_;
  const char* gyrocompass_unavailable_;
  std::map<std::string, std::int64_t> refusal_logged_ns_;
};

// outputs.command_clients as a list: split at commas, blanks trimmed, empty items dropped.
std::vector<std::string> parse_command_clients(const std::string& text);

}  // namespace rotahrs::daemon
