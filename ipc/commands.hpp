#pragma once
// Command validation, kept pure (no DDS, no clocks) so that every rule is
// unit-tested: the daemon takes a command off DDS, asks validate_command,
// acts only on kAccept and answers with the verdict either way.
#include <cstdint>
#include <string>

#include "ipc/rotahrs_snapshot.h"
#include "ipc/snapshot_enums.hpp"  // state_name

namespace rotahrs::ipc {

// Values as rotahrs::dds::CommandKind in idl/rotahrs.idl (checked in ipc/dds.cpp). A fixed underlying
// type lets a malformed value off the wire be represented and rejected.
enum class CommandKind : std::uint32_t {
  kSetHeading = 0,
  kStartCalibration = 1,
  kPark = 2,
  kResume = 3,
  kGyrocompass = 4,  // north from the Earth rate again: realigns at rest
};

struct Command {
  std::string client_id;         // who asked; echoed in the reply
  std::uint64_t request_id = 0;  // != 0, fresh per request
  CommandKind kind = CommandKind::kPark;
  double heading_deg = 0.0;  // kSetHeading only
};

// The part of the daemon's state a command's preconditions depend on.
struct DaemonStateView {
  rotahrs_state state = ROTAHRS_STATE_STARTING;
  rotahrs_mode mode = ROTAHRS_MODE_ROTATING;
  double vehicle_rate_deg_s = 0.0;                // |vehicle angular rate| of the latest record, deg/s; NaN: none
  const char* gyrocompass_unavailable = nullptr;  // why the configuration cannot gyrocompass; nullptr: it can
};

// Gyrocompassing averages the Earth rate, 0.004 deg/s: the vehicle must be at
// rest. A moored or swinging vehicle turns at degrees per second; a still
// one shows the gyro noise of one record, 0.09 deg/s for the paper's gyro
// at 200 Hz. Above this the command is refused, deg/s.
inline constexpr double kGyrocompassMaxRateDegS = 0.5;

struct CommandVerdict {
  bool accepted = false;
  std::string reason;  // empty when accepted; otherwise says what and why
};

inline constexpr std::size_t kMaxClientIdLength = 64;  // string<64> in the IDL

CommandVerdict validate_command(const Command& command, const DaemonStateView& daemon);

const char* to_string(CommandKind kind);  // "set-heading", ...; "unknown" if malformed

}  // namespace rotahrs::ipc
