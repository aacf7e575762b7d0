#pragma once
// spdlog for the non-real-time threads: stderr (the journal under systemd)
// and optionally a file that SIGHUP reopens (logrotate). The real-time
// threads never log: their events come through a ring, logged here.
#include <cstdint>
#include <string>
#include <string_view>

#include "daemon/config.hpp"
#include "daemon/rings.hpp"

namespace rotahrs::daemon {

// Text from outside (a command's client id, a reason quoting it) made safe
// for one log line: backslash, control characters and bytes outside printable
// ASCII become \\, \n, \r, \t or \xNN, so a client cannot forge lines or
// send terminal escapes to whoever reads the log.
std::string log_safe(std::string_view text);

// (Re)creates the default logger. Returns an error text, or empty.
std::string setup_logging(const DaemonSettings& settings);

// Logs (and empties) one real-time thread's event ring; times from t0_ns, daemon time zero.
void log_events(Ring<Event>& events, std::int64_t t0_ns);

}  // namespace rotahrs::daemon
