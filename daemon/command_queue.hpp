#pragma once
// Commands from their sources (the DDS sink, tests) to the housekeeping
// thread: the narrow interface a command source gets instead of the daemon.
// A mutex between non-real-time threads; never used from a real-time thread.
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "daemon/backends.hpp"

namespace rotahrs::daemon {

// A command the daemon acts on, already validated (ipc::validate_command
// against the published state): the source posts it, housekeeping applies it.
struct DaemonCommand {
  enum class Kind : std::uint8_t { kSetHeading, kCalibrate, kPark, kResume };
  Kind kind = Kind::kPark;
  double heading_deg = 0.0;  // kSetHeading, compass deg in [0, 360)
};

class CommandQueue {
 public:
  // An accepted command: applied on the housekeeping thread's next period.
  void post(const DaemonCommand& command);
  // Every command's verdict, accepted or not, for the status counters; a
  // rejection's reason becomes the status detail.
  void verdict(bool accepted, const std::string& reason);

  // Housekeeping: the commands posted since the last call, in order; the
  // verdict counters into st, and the latest rejection as st.detail.
  std::vector<DaemonCommand> take(DaemonStatus& st);

 private:
  std::mutex mutex_;
  std::vector<DaemonCommand> commands_;        // under mutex_
  std::uint64_t accepted_ = 0, rejected_ = 0;  // under mutex_
  std::string detail_;                         // under mutex_
};

}  // namespace rotahrs::daemon
