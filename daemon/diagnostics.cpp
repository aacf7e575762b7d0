#include "daemon/diagnostics.hpp"

#include <string>

#include <spdlog/fmt/fmt.h>

#include "daemon/nmea.hpp"

namespace rotahrs::daemon {
namespace {

using ipc::DiagnosticLevel;
using ipc::DiagnosticStatus;

// Builds one status: the first (most severe) reason found sets level and message.
class Status {
 public:
  explicit Status(const char* subsystem) {
    s_.name = std::string("rotahrs: ") + subsystem;
    s_.hardware_id = "rotahrs";
  }
  // Keeps the first reason of the highest level (STALE, 3, only arises before any data).
  void raise(DiagnosticLevel level, const std::string& why) {
    if (!s_.message.empty() && static_cast<int>(level) <= static_cast<int>(s_.level)) return;
    s_.level = level;
    s_.message = why;
  }
  void value(const char* key, std::uint64_t v) { s_.values.emplace_back(key, std::to_string(v)); }
  void value(const char* key, bool v) { s_.values.emplace_back(key, v ? "true" : "false"); }
  void value(const char* key, double v) { s_.values.emplace_back(key, fmt::format("{:.3f}", v)); }
  void value(const char* key, const char* v) { s_.values.emplace_back(key, v); }
  DiagnosticStatus done(const char* healthy) {
    if (s_.message.empty()) s_.message = healthy;
    return s_;
  }

 private:
  DiagnosticStatus s_;
};

DiagnosticStatus imu_status(const DaemonStatus& st, const DiagnosticsBaseline& prev) {
  Status s("IMU");
  const NavCounters& n = st.last.counters;
  if (st.counters.imu_samples == 0) s.raise(DiagnosticLevel::kStale, "no IMU sample yet");
  // The cause before its symptom: a vanished device is also a stale IMU.
  if (st.flags.imu_vanished)
    s.raise(DiagnosticLevel::kError, "IMU device vanished (driver unbound or unplugged): set up again when it returns");
  if (st.flags.imu_stale) s.raise(DiagnosticLevel::kError, "no IMU sample within imu.stale_timeout_s");
  if (n.rejected() > prev.nav.rejected())
    s.raise(DiagnosticLevel::kWarn, "samples rejected (NaN, range, saturated, time)");
  if (n.gaps > prev.nav.gaps) s.raise(DiagnosticLevel::kWarn, "IMU gap bridged with the encoders");
  if (n.clock_jumps > prev.nav.clock_jumps) s.raise(DiagnosticLevel::kWarn, "IMU clock jumped");
  if (st.counters.imu_ring_overflows > prev.counters.imu_ring_overflows)
    s.raise(DiagnosticLevel::kWarn, "IMU ring overflowed: samples lost");
  s.value("samples", st.counters.imu_samples);
  s.value("rejected_nonfinite", n.rejected_nonfinite);
  s.value("rejected_out_of_range", n.rejected_out_of_range);
  s.value("rejected_saturated", n.rejected_saturated);
  s.value("rejected_non_monotonic", n.rejected_non_monotonic);
  s.value("gaps", n.gaps);
  s.value("clock_jumps", n.clock_jumps);
  s.value("stale_episodes", st.counters.imu_stale_episodes);
  s.value("reconnects", st.counters.imu_reconnects);
  s.value("ring_overflows", st.counters.imu_ring_overflows);
  s.value("deadline_misses", st.counters.imu_deadline_misses);
  return s.done("samples arriving");
}

DiagnosticStatus table_status(const DaemonStatus& st, const DiagnosticsBaseline& prev) {
  Status s("table");
  const NavCounters& n = st.last.counters;
  // The cause before its symptom: lines that no longer switch also stall the table.
  if (st.flags.motor_line_error != 0)
    s.raise(DiagnosticLevel::kError, "motor lines failed (chip removed?): the table no longer follows its commands");
  if (st.flags.stall) s.raise(DiagnosticLevel::kError, "stall: the encoders do not follow the command");
  if (st.flags.rotation_stopped)
    s.raise(DiagnosticLevel::kWarn, "not running the rotary scheme: heading drift is not cancelled");
  if (n.table_unknown > prev.nav.table_unknown)
    s.raise(DiagnosticLevel::kWarn, "records without a near encoder sample (table angle unknown)");
  if (st.counters.encoder_ring_overflows > prev.counters.encoder_ring_overflows)
    s.raise(DiagnosticLevel::kWarn, "encoder ring overflowed: samples lost");
  s.value("rotation_active", !st.flags.rotation_stopped);
  s.value("parked", st.flags.parked);
  s.value("stalls", st.counters.stalls);
  s.value("encoder_samples", st.counters.encoder_samples);
  s.value("encoder_extrapolated", n.encoder_extrapolated);
  s.value("table_unknown", n.table_unknown);
  s.value("ring_overflows", st.counters.encoder_ring_overflows);
  s.value("deadline_misses", st.counters.motor_deadline_misses);
  return s.done("running the rotary scheme");
}

DiagnosticStatus estimator_status(const DaemonStatus& st, const DiagnosticsBaseline& prev) {
  Status s("estimator");
  const NavOutput& out = st.last;
  const NmeaValidity valid = nmea_validity(out);
  if (st.counters.outputs == 0) s.raise(DiagnosticLevel::kStale, "no estimate yet");
  if (st.state == DaemonState::kDegradedImuStale) s.raise(DiagnosticLevel::kError, "no estimate: the IMU is stale");
  if (out.state != NavState::kNavigating)
    s.raise(DiagnosticLevel::kWarn, "levelling: no attitude yet");
  else if (!valid.attitude)
    s.raise(DiagnosticLevel::kError, "attitude not valid (table angle unknown or 1-sigma 180 deg)");
  if (out.state == NavState::kNavigating && !valid.heading)
    s.raise(DiagnosticLevel::kWarn, "no heading reference: heading unknown until set-heading");
  if (out.counters.realignments > prev.nav.realignments)
    s.raise(DiagnosticLevel::kWarn, "levelled again after an interruption");
  if (out.counters.filter_resets > prev.nav.filter_resets) s.raise(DiagnosticLevel::kWarn, "filter reset");
  s.value("state", to_string(st.state));
  s.value("pitch_deg", out.pitch_deg);
  s.value("roll_deg", out.roll_deg);
  s.value("heading_deg", out.heading_deg);
  s.value("sigma_pitch_deg", out.sigma_deg[0]);
  s.value("sigma_roll_deg", out.sigma_deg[1]);
  s.value("sigma_heading_deg", out.sigma_deg[2]);
  s.value("heading_known", valid.heading);
  s.value("gyro_cal_valid", out.flags.gyro_cal_valid);
  s.value("records", st.counters.outputs);
  s.value("realignments", out.counters.realignments);
  s.value("filter_resets", out.counters.filter_resets);
  s.value("deadline_misses", st.counters.estimator_deadline_misses);
  return s.done("navigating");
}

DiagnosticStatus outputs_status(const DaemonStatus& st, const DiagnosticsBaseline& prev, std::uint64_t dds_errors) {
  Status s("outputs");
  const DaemonCounters& c = st.counters;
  if (dds_errors > prev.dds_errors) s.raise(DiagnosticLevel::kError, "DDS writes failed");
  if (c.nmea.errors > prev.counters.nmea.errors) s.raise(DiagnosticLevel::kError, "NMEA sends failed");
  if (c.output_ring_overflows > prev.counters.output_ring_overflows)
    s.raise(DiagnosticLevel::kWarn, "output ring overflowed: records lost");
  if (c.event_ring_overflows > prev.counters.event_ring_overflows)
    s.raise(DiagnosticLevel::kWarn, "event ring overflowed: log events lost");
  if (c.nmea.dropped > prev.counters.nmea.dropped)
    s.raise(DiagnosticLevel::kWarn, "NMEA epochs dropped (socket or tty buffer full)");
  s.value("dds_attitude", c.dds_written.attitude);
  s.value("dds_ros_imu", c.dds_written.ros_imu);
  s.value("dds_status", c.dds_written.status);
  s.value("dds_errors", dds_errors);
  s.value("nmea_sent", c.nmea.sent);
  s.value("nmea_dropped", c.nmea.dropped);
  s.value("nmea_errors", c.nmea.errors);
  s.value("output_ring_overflows", c.output_ring_overflows);
  s.value("commands_accepted", c.commands_accepted);
  s.value("commands_rejected", c.commands_rejected);
  return s.done("publishing");
}

}  // namespace

DiagnosticsBaseline diagnostics_baseline(const DaemonStatus& st, std::uint64_t dds_errors) {
  return {st.counters, st.last.counters, dds_errors};
}

std::vector<ipc::DiagnosticStatus> make_diagnostics(const DaemonStatus& st, const DiagnosticsBaseline& prev,
                                                    std::uint64_t dds_errors) {
  return {imu_status(st, prev), table_status(st, prev), estimator_status(st, prev),
          outputs_status(st, prev, dds_errors)};
}

}  // namespace rotahrs::daemon
