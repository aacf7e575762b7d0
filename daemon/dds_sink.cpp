#include "daemon/dds_sink.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <spdlog/spdlog.h>

#include "daemon/logging.hpp"
#include "daemon/rt.hpp"
#include "daemon/snapshot_sink.hpp"
#include "ipc/security.hpp"

namespace rotahrs::daemon {
namespace {

std::int64_t period_ns(double rate_hz) { return rate_hz > 0.0 ? std::llround(1e9 / rate_hz) : 0; }

DaemonCommand to_daemon_command(const ipc::Command& c) {
  DaemonCommand d;
  d.heading_deg = c.heading_deg;
  switch (c.kind) {
    case ipc::CommandKind::kSetHeading:
      d.kind = DaemonCommand::Kind::kSetHeading;
      break;
    case ipc::CommandKind::kStartCalibration:
      d.kind = DaemonCommand::Kind::kCalibrate;
      break;
    case ipc::CommandKind::kPark:
      d.kind = DaemonCommand::Kind::kPark;
      break;
    case ipc::CommandKind::kResume:
      d.kind = DaemonCommand::Kind::kResume;
      break;
    case ipc::CommandKind::kGyrocompass:
      d.kind = DaemonCommand::Kind::kGyrocompass;
      break;
  }
  return d;
}

// The state an accepted command leads to, for the reply (it takes effect within a period).
rotahrs_state state_after(ipc::CommandKind kind, rotahrs_state now) {
  switch (kind) {
    case ipc::CommandKind::kPark:
      return ROTAHRS_STATE_PARKED;
    case ipc::CommandKind::kResume:
      return ROTAHRS_STATE_RUNNING;
    case ipc::CommandKind::kStartCalibration:
      return ROTAHRS_STATE_CALIBRATING;
    case ipc::CommandKind::kGyrocompass:
      return ROTAHRS_STATE_ALIGNING;
    case ipc::CommandKind::kSetHeading:
      break;
  }
  return now;
}

rotahrs_dds_ImuRaw to_imu_raw(const NavOutput& out) {
  rotahrs_dds_ImuRaw r{};
  r.t_ns = out.t_ns;
  for (std::size_t i = 0; i < 3; ++i) {
    r.gyro_b_rad_s[i] = out.gyro_b_rad_s[i];
    r.accel_b_m_s2[i] = out.accel_b_m_s2[i];
  }
  r.table_az_rad = out.table.outer_z_rad;
  r.table_ay_rad = out.table.inner_y_rad;
  return r;
}

}  // namespace

void log_command(const ipc::Command& command, const ipc::CommandVerdict& verdict) {
  // The client id and the reason come off the network: escaped (log_safe).
  if (verdict.accepted)
    spdlog::info("command {} from '{}' (request {}) accepted", ipc::to_string(command.kind),
                 log_safe(command.client_id), command.request_id);
  else
    spdlog::warn("command {} from '{}' (request {}) rejected: {}", ipc::to_string(command.kind),
                 log_safe(command.client_id), command.request_id, log_safe(verdict.reason));
}

ipc::DdsSettings dds_settings(const OutputSettings& o) {
  ipc::DdsSettings d;
  d.domain_id = o.dds_domain < 0 ? DDS_DOMAIN_DEFAULT : static_cast<dds_domainid_t>(o.dds_domain);
  d.ros_imu_topic = o.ros_imu_topic;
  d.imu_frame_id = o.imu_frame_id;
  if (!o.dds_config.empty()) {
    std::ifstream in(o.dds_config);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in || text.str().empty())
      throw ipc::DdsError(std::string("outputs.dds_config: cannot read ").append(o.dds_config));
    d.config_xml = text.str();
    // Its own domain instance needs a number: unless given, the one the
    // configuration's Security section is for (a secure file must not leave
    // the daemon on another, insecure domain), else Cyclone's default, 0.
    if (d.domain_id == DDS_DOMAIN_DEFAULT) {
      const std::string id = ipc::security::parse_cyclone_config(d.config_xml).domain_id;
      d.domain_id = !id.empty() && id.size() <= 3 && id.find_first_not_of("0123456789") == std::string::npos
                        ? static_cast<dds_domainid_t>(std::stoul(id))
                        : 0;
    }
  }
  return d;
}

DdsSink::DdsSink(const OutputSettings& outputs, CommandQueue& commands, std::uint64_t writer_generation,
                 const char* gyrocompass_unavailable)
    : settings_(outputs),
      commands_(commands),
      writer_generation_(writer_generation),
      node_(dds_settings(outputs)),
      publisher_(node_, outputs.imu_raw_rate_hz > 0.0, outputs.ros_diagnostics),
      attitude_period_ns_(period_ns(outputs.attitude_rate_hz)),
      raw_period_ns_(period_ns(outputs.imu_raw_rate_hz)),
      status_period_ns_(period_ns(outputs.status_rate_hz)),
      allowed_clients_(parse_command_clients(outputs.command_clients)),
      gyrocompass_unavailable_(gyrocompass_unavailable) {}

template <class F>
bool DdsSink::guarded(const char* what, F&& action) {
  try {
    action();
    return true;
  } catch (const std::exception& e) {
    if (errors_++ % 100 == 0) spdlog::error("DDS {} failed ({} failures so far): {}", what, errors_, e.what());
    return false;
  }
}

void DdsSink::add_counters(DaemonCounters& c) const { c.dds_written = written_; }

SnapshotStatus DdsSink::published_status(const DaemonStatus& status, bool saturated) const {
  SnapshotStatus s = snapshot_status(status);
  if (saturated) s.status_flags |= ROTAHRS_FLAG_SENSOR_SATURATED;
  return s;
}

void DdsSink::on_output(const NavOutput& out, const DaemonStatus& status) {
  ++records_;
  last_ = out;
  have_record_ = true;
  saturated_ = saturation_.update(out);
  const bool attitude_due = out.t_ns >= next_attitude_ns_;
  const bool raw_due = raw_period_ns_ > 0 && out.t_ns >= next_raw_ns_;
  if (!attitude_due && !raw_due) return;
  if (attitude_due) {
    // On the record clock: the rate holds however the records arrive in bursts.
    next_attitude_ns_ = std::max(next_attitude_ns_ + attitude_period_ns_, out.t_ns);
    const ipc::Snapshot s = make_snapshot(out, records_, published_status(status, saturated_));
    if (guarded("attitude", [&] { publisher_.publish_attitude(s); })) ++written_.attitude;
    if (guarded("ROS Imu", [&] { publisher_.publish_ros_imu(s); })) ++written_.ros_imu;
  }
  if (raw_due) {
    next_raw_ns_ = std::max(next_raw_ns_ + raw_period_ns_, out.t_ns);
    if (guarded("imu_raw", [&] { publisher_.publish_imu_raw(to_imu_raw(out)); })) ++written_.imu_raw;
  }
}

std::int64_t DdsSink::next_record_due_ns() const {
  return raw_period_ns_ > 0 ? std::min(next_attitude_ns_, next_raw_ns_) : next_attitude_ns_;
}

void DdsSink::publish_status(const DaemonStatus& status) {
  const ipc::Snapshot s =
      make_snapshot(have_record_ ? last_ : NavOutput{}, records_, published_status(status, saturated_));
  if (guarded("status", [&] { publisher_.publish_status(s, writer_generation_, status.detail); })) ++written_.status;
  next_status_ns_ = monotonic_ns() + status_period_ns_;
}

void DdsSink::publish_diagnostics(const DaemonStatus& status) {
  next_diagnostics_ns_ = monotonic_ns() + kDiagnosticsPeriodNs;
  if (!settings_.ros_diagnostics) return;
  const std::vector<ipc::DiagnosticStatus> d = make_diagnostics(status, diagnostics_seen_, errors_);
  diagnostics_seen_ = diagnostics_baseline(status, errors_);
  if (guarded("diagnostics", [&] { publisher_.publish_diagnostics(d); })) ++written_.diagnostics;
}

// A state change goes out at once on both: a subscriber sees a 1 s IMU gap
// even when it falls between two periodic arrays.
void DdsSink::on_state(const DaemonStatus& status) {
  publish_status(status);
  publish_diagnostics(status);
}

void DdsSink::on_tick(const DaemonStatus& status) {
  handle_commands(status);
  if (monotonic_ns() >= next_status_ns_) publish_status(status);
  if (monotonic_ns() >= next_diagnostics_ns_) publish_diagnostics(status);
}

std::vector<std::string> parse_command_clients(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    std::string item = text.substr(start, comma - start);
    const std::size_t a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    if (a != std::string::npos) out.push_back(item.substr(a, b - a + 1));
    start = comma + 1;
  }
  return out;
}

void DdsSink::refuse_unlisted(const ipc::Command& command, rotahrs_state state) {
  const ipc::CommandVerdict verdict{
      false, "refused: client '" + command.client_id.substr(0, 64) + "' is not in outputs.command_clients"};
  commands_.verdict(false, verdict.reason);
  guarded("command reply", [&] { publisher_.reply(command, verdict, state); });
  // Once a minute per client: a refused client that retries must not fill the log.
  constexpr std::int64_t kMinuteNs = 60'000'000'000;
  constexpr std::size_t kMaxRemembered = 256;
  const std::int64_t now = monotonic_ns();
  auto it = refusal_logged_ns_.find(command.client_id);
  if (it != refusal_logged_ns_.end() && now - it->second < kMinuteNs) return;
  if (it == refusal_logged_ns_.end()) {
    if (refusal_logged_ns_.size() >= kMaxRemembered) refusal_logged_ns_.clear();
    it = refusal_logged_ns_.emplace(command.client_id, now).first;
  }
  it->second = now;
  spdlog::warn(
      "command {} from '{}' (request {}) refused: not in outputs.command_clients (logged once a minute "
      "per client; client ids are what clients say they are: use DDS Security, docs/security.md)",
      ipc::to_string(command.kind), log_safe(command.client_id), command.request_id);
}

void DdsSink::handle_commands(const DaemonStatus& status) {
  const SnapshotStatus published = snapshot_status(status);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto& w = status.last.w_nd_d_rad_s;
  const ipc::DaemonStateView view{
      static_cast<rotahrs_state>(published.state), static_cast<rotahrs_mode>(published.mode),
      status.counters.outputs > 0 ? std::hypot(w[0], w[1], w[2]) * kRadToDeg : nan, gyrocompass_unavailable_};
  for (int i = 0; i < kMaxCommandsPerTick; ++i) {
    std::optional<ipc::Command> command;
    guarded("take command", [&] { command = publisher_.take_command(); });
    if (!command) return;
    if (!commands_.admit(command->client_id, monotonic_ns())) {
      if (const std::uint64_t n = commands_.dropped(); n % 100 == 1)
        spdlog::warn("command {} from '{}' (request {}) dropped: the client is over its rate ({} dropped so far)",
                     ipc::to_string(command->kind), log_safe(command->client_id), command->request_id, n);
      continue;
    }
    const bool allowed = allowed_clients_.empty() || std::find(allowed_clients_.begin(), allowed_clients_.end(),
                                                               command->client_id) != allowed_clients_.end();
    if (!allowed) {
      refuse_unlisted(*command, view.state);
      continue;
    }
    ipc::CommandVerdict verdict = status.flags.stopping
                                      ? ipc::CommandVerdict{false, "daemon is stopping: commands refused"}
                                      : ipc::validate_command(*command, view);
    if (verdict.accepted && !commands_.post(to_daemon_command(*command)))
      verdict = {false, "daemon busy: too many commands waiting; send it again"};
    const rotahrs_state after = verdict.accepted ? state_after(command->kind, view.state) : view.state;
    log_command(*command, verdict);
    commands_.verdict(verdict.accepted, verdict.reason);
    guarded("command reply", [&] { publisher_.reply(*command, verdict, after); });
  }
}

}  // namespace rotahrs::daemon
