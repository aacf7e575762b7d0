#pragma once
// Chooses the IMU source and table driver from imu.backend / motor.backend:
// the one place that knows every backend.
#include <cstdint>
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

// The simulated world (SimRig, the shared plan) when a backend needs it
// (uses_sim_world), else nullptr: a hardware or replay run builds no simulator.
std::unique_ptr<SimWorld> make_sim_world(const DaemonConfig& cfg, const motor::Sequencer& seq, std::int64_t t0_ns);

// world: from make_sim_world. Throws (std::runtime_error,
// sensors::HardwareError) naming the backend and the file at fault.
Backends make_backends(const DaemonConfig& cfg, SimWorld* world, std::int64_t t0_ns);

}  // namespace rotahrs::daemon
