#pragma once
// The small state the daemon keeps across restarts, written atomically
// (storage/atomic_file.hpp) in the state directory.
#include <optional>
#include <string>

#include "daemon/backends.hpp"

namespace rotahrs::daemon {

struct PersistedState {
  bool parked = false;
  double outer_z_deg = 0.0, inner_y_deg = 0.0;                // table at exit
  double pitch_deg = 0.0, roll_deg = 0.0, heading_deg = 0.0;  // last attitude
  std::string state, reason;
  double uptime_s = 0.0;
  std::uint64_t imu_rejected = 0, gaps = 0, stalls = 0, ring_overflows = 0, deadline_misses = 0;
};

std::string state_file_path(const std::string& dir);
PersistedState persisted_from(const DaemonStatus& status, const std::string& reason);
// Returns an error text, or empty.
std::string write_state_file(const std::string& dir, const PersistedState& s);
// Nothing if the file is missing, unreadable or not a state file.
std::optional<PersistedState> read_state_file(const std::string& dir);
// Empty, or why the state file's path cannot hold the file (a directory there).
std::string state_file_problem(const std::string& dir);

}  // namespace rotahrs::daemon
