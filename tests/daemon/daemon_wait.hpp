#pragma once
// Watching an in-process Daemon from a test: whether a state transition
// happened, and a bounded wait for a condition on its status.
#include <chrono>
#include <thread>
#include <vector>

#include "daemon/daemon.hpp"

namespace rotahrs::daemon {

inline bool saw(const std::vector<Transition>& ts, DaemonState from, DaemonState to) {
  for (const auto& t : ts)
    if (t.from == from && t.to == to) return true;
  return false;
}

// Polls every 10 ms until `done` holds for the status or `bound` passed; the status then.
template <typename Done>
DaemonStatus wait_for(const Daemon& d, Done done, std::chrono::seconds bound) {
  const auto until = std::chrono::steady_clock::now() + bound;
  while (!done(d.status()) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return d.status();
}

}  // namespace rotahrs::daemon
