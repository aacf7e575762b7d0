#include "daemon/backend_factory.hpp"

#include <stdexcept>

#include "daemon/gpiod_backend.hpp"
#include "daemon/iio_backend.hpp"
#include "daemon/replay_backends.hpp"

namespace rotahrs::daemon {

std::unique_ptr<SimWorld> make_sim_world(const DaemonConfig& cfg, const motor::Sequencer& seq, std::int64_t t0_ns) {
  return uses_sim_world(cfg) ? std::make_unique<SimWorld>(cfg, seq, t0_ns) : nullptr;
}

Backends make_backends(const DaemonConfig& cfg, SimWorld* world, std::int64_t t0_ns) {
  if (uses_sim_world(cfg) && world == nullptr)
    throw std::logic_error("make_backends: a simulated backend needs the SimWorld of make_sim_world");
  Backends b;
  std::shared_ptr<const ReplayLog> log;
  if (cfg.imu.backend == ImuBackend::kReplay || cfg.motor.backend == MotorBackend::kReplay)
    log = load_replay_log(cfg.replay.log, t0_ns);

  switch (cfg.imu.backend) {
    case ImuBackend::kSim:
      b.imu = std::make_unique<SimImu>(cfg, *world);
      break;
    case ImuBackend::kIio:
      b.imu = std::make_unique<IioImuSource>(cfg.imu);
      break;
    case ImuBackend::kReplay:
      b.imu = std::make_unique<ReplayImu>(log);
      break;
  }
  switch (cfg.motor.backend) {
    case MotorBackend::kSim:
      b.table = std::make_unique<SimTable>(cfg, *world);
      break;
    case MotorBackend::kGpiod:
      b.table = make_gpiod_table(cfg.motor);
      break;
    case MotorBackend::kReplay:
      b.table = std::make_unique<ReplayTable>(log, cfg.motor.stall_threshold_deg);
      break;
  }
  b.simulated = simulated_rig(cfg);
  return b;
}

}  // namespace rotahrs::daemon
