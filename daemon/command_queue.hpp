#pragma once
// Commands from their sources (the DDS sink, tests) to the housekeeping
// thread: the narrow interface a command source gets instead of the daemon.
// A mutex between non-real-time threads; never used from a real-time thread.
//
// A flood of commands (issue 12, defect 6) must not deny service to the
// others: each client (by its client_id) has a token bucket, so a client
// beyond its rate loses only its own commands, and the queue is bounded, so
// no source can grow it. What is dropped is counted, never answered: a reply
// per dropped command would make the flood cost the daemon twice.
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/backends.hpp"

namespace rotahrs::daemon {

// A command the daemon acts on, already validated (ipc::validate_command
// against the published state): the source posts it, housekeeping applies it.
struct DaemonCommand {
  enum class Kind : std::uint8_t { kSetHeading, kCalibrate, kPark, kResume, kGyrocompass };
  Kind kind = Kind::kPark;
  double heading_deg = 0.0;  // kSetHeading, compass deg in [0, 360)
};

// Commands are operator and mission actions, a few a minute; the limits
// leave a scripted client ten at once and two a second after that, while a
// flooding one is cut to the same.
struct CommandLimits {
  double rate_per_s = 2.0;          // tokens a client regains per second
  double burst = 10.0;              // tokens a client has at most (and at first)
  std::size_t max_clients = 64;     // clients remembered; the longest quiet one is forgotten
  std::size_t queue_capacity = 64;  // accepted commands waiting for housekeeping
};

// One token bucket per client_id; pure (the caller gives the time), for tests.
// The ids are what clients say they are: this keeps a runaway or careless
// client from starving the others, not a peer forging ids (DDS security's part).
class CommandRateLimiter {
 public:
  explicit CommandRateLimiter(const CommandLimits& limits = {}) : limits_(limits) {}
  // True if the client may send a command now (and takes its token).
  bool admit(std::string_view client_id, std::int64_t now_ns);
  std::size_t clients() const { return buckets_.size(); }

 private:
  struct Bucket {
    double tokens = 0.0;
    std::int64_t last_ns = 0;
  };
  CommandLimits limits_;
  std::map<std::string, Bucket, std::less<>> buckets_;
};

class CommandQueue {
 public:
  explicit CommandQueue(const CommandLimits& limits = {}) : limits_(limits), limiter_(limits) {}

  // Before validation: false if the client is over its rate; the command is
  // then dropped (counted, not answered).
  bool admit(std::string_view client_id, std::int64_t now_ns);
  // An accepted command: applied on the housekeeping thread's next period.
  // False if the queue is full: the source then answers it as rejected.
  bool post(const DaemonCommand& command);
  // Every command's verdict, accepted or not, for the status counters; a
  // rejection's reason becomes the status detail.
  void verdict(bool accepted, const std::string& reason);

  // Housekeeping: the commands posted since the last call, in order; the
  // verdict and drop counters into st, and the latest rejection as st.detail.
  std::vector<DaemonCommand> take(DaemonStatus& st);

  std::uint64_t dropped() const;

 private:
  CommandLimits limits_;
  mutable std::mutex mutex_;
  CommandRateLimiter limiter_;                               // under mutex_
  std::vector<DaemonCommand> commands_;                      // under mutex_
  std::uint64_t accepted_ = 0, rejected_ = 0, dropped_ = 0;  // under mutex_
  std::string detail_;                                       // under mutex_
};

}  // namespace rotahrs::daemon
