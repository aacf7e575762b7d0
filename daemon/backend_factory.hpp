#pragma once
// Chooses the IMU source and table driver from imu.backend / motor.backend:
// the one place that knows every backend.
#include <memory>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "daemon/sim_backends.hpp"

namespace rotahrs::daemon {

struct Backends {
  std::unique_ptr<ImuSource> imu;
  std::unique_ptr<TableDriver> table;
  bool simulated = false;  // both from the simulator: its truth is the reference
};

// Throws (std::runtime_error, sensors::HardwareError) naming the backend and
// the file at fault.
Backends make_backends(const DaemonConfig& cfg, SimWorld& world, std::int64_t t0_ns);

}  // namespace rotahrs::daemon
