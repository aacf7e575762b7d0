#pragma once
// systemd on the housekeeping thread (Type=notify): READY=1, STATUS= the
// state, STOPPING=1, and WATCHDOG=1 only while every real-time loop makes
// progress, so a stuck loop gets the daemon restarted. Without systemd
// (no NOTIFY_SOCKET) every call is a no-op.
#include <array>
#include <chrono>
#include <cstdint>

#include "daemon/backends.hpp"

namespace rotahrs::daemon {

class SystemdNotifier {
 public:
  SystemdNotifier();  // reads WATCHDOG_USEC
  void ready(DaemonState state);
  void status(DaemonState state);
  void stopping();
  // Each period, with the iteration counts of the IMU, motor and estimator
  // loops: pings at a quarter of the watchdog period if all three advanced
  // since the last ping, else warns and withholds it.
  void watchdog(const std::array<std::uint64_t, 3>& loop_iterations);

 private:
  bool watchdog_ = false;
  std::chrono::microseconds ping_interval_{0};
  std::chrono::steady_clock::time_point last_ping_;
  std::array<std::uint64_t, 3> seen_{};
};

}  // namespace rotahrs::daemon
