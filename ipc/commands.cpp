#include "ipc/commands.hpp"

#include <cmath>
#include <cstdio>

namespace rotahrs::ipc {
namespace {

CommandVerdict reject(std::string reason) { return {false, std::move(reason)}; }

CommandVerdict wrong_state(const Command& command, const DaemonStateView& daemon, const char* needed) {
  return reject(std::string(to_string(command.kind)) + " needs state " + needed + ", daemon is " +
                state_name(daemon.state));
}

}  // namespace

const char* to_string(CommandKind kind) {
  switch (kind) {
    case CommandKind::kSetHeading:
      return "set-heading";
    case CommandKind::kStartCalibration:
      return "calibrate";
    case CommandKind::kPark:
      return "park";
    case CommandKind::kResume:
      return "resume";
    case CommandKind::kGyrocompass:
      return "gyrocompass";
  }
  return "unknown";
}

CommandVerdict validate_command(const Command& command, const DaemonStateView& daemon) {
  // 1. Malformed: nothing else is looked at until the request itself is sound.
  if (command.client_id.empty() || command.client_id.size() > kMaxClientIdLength) {
    return reject("malformed: client_id must be 1.." + std::to_string(kMaxClientIdLength) + " characters");
  }
  if (command.request_id == 0) return reject("malformed: request_id must be non-zero");
  if (std::string(to_string(command.kind)) == "unknown") {
    return reject("malformed: unknown command kind " + std::to_string(static_cast<std::uint32_t>(command.kind)));
  }

  // 2. Ranges.
  if (command.kind == CommandKind::kSetHeading &&
      !(std::isfinite(command.heading_deg) && command.heading_deg >= 0.0 && command.heading_deg < 360.0)) {
    return reject("set-heading: heading_deg " + std::to_string(command.heading_deg) + " outside [0, 360)");
  }

  // 3. State preconditions.
  const rotahrs_state s = daemon.state;
  switch (command.kind) {
    case CommandKind::kSetHeading:
      // The heading reference is applied to a levelled estimate; never mid-calibration.
      if (s != ROTAHRS_STATE_ALIGNING && s != ROTAHRS_STATE_RUNNING && s != ROTAHRS_STATE_PARKED) {
        return wrong_state(command, daemon, "aligning, running or parked");
      }
      break;
    case CommandKind::kStartCalibration:
      // Calibration turns the table: the rotating mode and a settled estimator are needed.
      // A parked table (parking, parked) stays parked until resume.
      if (s == ROTAHRS_STATE_PARKED) return reject("calibrate: the table is parked until resume; send resume first");
      if (s != ROTAHRS_STATE_RUNNING) return wrong_state(command, daemon, "running");
      if (daemon.mode != ROTAHRS_MODE_ROTATING) return reject("calibrate needs the rotating table mode");
      break;
    case CommandKind::kPark:
      // Parking is the safe action, allowed from a fault too; only idempotence is refused.
      if (s == ROTAHRS_STATE_PARKED) return reject("park: already parked");
      if (s == ROTAHRS_STATE_STARTING) return wrong_state(command, daemon, "other than starting");
      break;
    case CommandKind::kResume:
      if (s != ROTAHRS_STATE_PARKED) return wrong_state(command, daemon, "parked");
      break;
    case CommandKind::kGyrocompass:
      // The rotating table cancels the gyro bias; a vehicle at rest leaves the Earth rate.
      if (daemon.gyrocompass_unavailable != nullptr)
        return reject(std::string("gyrocompass: ") + daemon.gyrocompass_unavailable);
      if (s == ROTAHRS_STATE_PARKED) return reject("gyrocompass: the table is parked until resume; send resume first");
      if (s != ROTAHRS_STATE_RUNNING && s != ROTAHRS_STATE_ALIGNING)
        return wrong_state(command, daemon, "aligning or running");
      if (daemon.mode != ROTAHRS_MODE_ROTATING) return reject("gyrocompass needs the rotating table mode");
      if (!(daemon.vehicle_rate_deg_s <= kGyrocompassMaxRateDegS)) {
        char why[160];
        std::snprintf(why, sizeof why,
                      "gyrocompass: the vehicle turns at %.2f deg/s; it must be at rest (<= %.1f deg/s)",
                      daemon.vehicle_rate_deg_s, kGyrocompassMaxRateDegS);
        return reject(why);
      }
      break;
  }
  return {true, {}};
}

}  // namespace rotahrs::ipc
