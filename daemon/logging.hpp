#pragma once
// spdlog for the non-real-time threads: stderr (the journal under systemd)
// and optionally a file that SIGHUP reopens (logrotate).
#include <string>

#include "daemon/config.hpp"

namespace rotahrs::daemon {

// (Re)creates the default logger. Returns an error text, or empty.
std::string setup_logging(const DaemonSettings& settings);

}  // namespace rotahrs::daemon
