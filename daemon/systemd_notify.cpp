#include "daemon/systemd_notify.hpp"

#include <systemd/sd-daemon.h>

#include <spdlog/spdlog.h>

namespace rotahrs::daemon {

SystemdNotifier::SystemdNotifier() : last_ping_(std::chrono::steady_clock::now()) {
  std::uint64_t usec = 0;
  watchdog_ = sd_watchdog_enabled(0, &usec) > 0;
  ping_interval_ = std::chrono::microseconds(usec / 4);
}

void SystemdNotifier::ready(DaemonState state) { sd_notifyf(0, "READY=1\nSTATUS=%s", to_string(state)); }

void SystemdNotifier::status(DaemonState state) { sd_notifyf(0, "STATUS=%s", to_string(state)); }

void SystemdNotifier::stopping() { sd_notify(0, "STOPPING=1"); }

void SystemdNotifier::watchdog(const std::array<std::uint64_t, 3>& now_seen) {
  const auto wall = std::chrono::steady_clock::now();
  if (!watchdog_ || wall - last_ping_ < ping_interval_) return;
  const bool all_progress = now_seen[0] > seen_[0] && now_seen[1] > seen_[1] && now_seen[2] > seen_[2];
  if (all_progress)
    sd_notify(0, "WATCHDOG=1");
  else
    spdlog::warn("watchdog withheld: a real-time loop made no progress");
  seen_ = now_seen;
  last_ping_ = wall;
}

}  // namespace rotahrs::daemon
