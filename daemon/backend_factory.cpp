#include "daemon/backend_factory.hpp"

#include <stdexcept>

#include "daemon/gpiod_backend.hpp"
#include "daemon/iio_backend.hpp"
#include "daemon/replay_backends.hpp"

namespace rotahrs::daemon {

Backends make_backends(const DaemonConfig& cfg, SimWorld& world, std::int64_t t0_ns) {
  Backends b;
  std::shared_ptr<const ReplayLog> log;
  if (cfg.imu.backend == "replay" || cfg.motor.backend == "replay") log = load_replay_log(cfg.replay.log, t0_ns);

  if (cfg.imu.backend == "sim")
    b.imu = std::make_unique<SimImu>(cfg, world);
  else if (cfg.imu.backend == "iio")
    b.imu = std::make_unique<IioImuSource>(cfg.imu);
  else if (cfg.imu.backend == "replay")
    b.imu = std::make_unique<ReplayImu>(log);
  else
    throw std::runtime_error("imu.backend: unknown backend \"" + cfg.imu.backend + "\"");

  if (cfg.motor.backend == "sim")
    b.table = std::make_unique<SimTable>(cfg, world);
  else if (cfg.motor.backend == "gpiod")
    b.table = make_gpiod_table(cfg.motor);
  else if (cfg.motor.backend == "replay")
    b.table = std::make_unique<ReplayTable>(log, cfg.motor.stall_threshold_deg);
  else
    throw std::runtime_error("motor.backend: unknown backend \"" + cfg.motor.backend + "\"");

  b.simulated = cfg.imu.backend == "sim" && cfg.motor.backend == "sim";
  return b;
}

}  // namespace rotahrs::daemon
