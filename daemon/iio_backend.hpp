#pragma once
// Backend imu.backend = "iio": sensors::IioImu behind ImuSource. IioImu reads
// records in chunks; this hands them out one at a time, stamped at the
// source (the IIO timestamp channel, CLOCK_MONOTONIC with the default
// imu.iio.timestamp_clock).
#include <atomic>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "daemon/rt.hpp"
#include "sensors/iio_imu.hpp"

namespace rotahrs::daemon {

class IioImuSource : public ImuSource {
 public:
  // Sets the device up (sensors::HardwareError naming the file at fault).
  explicit IioImuSource(const ImuSettings& s);
  // Real-time safe. A timeout, a read error or a vanished device returns
  // kNone (the estimator then reports the IMU stale); errors are counted and
  // the last one kept for the housekeeping side.
  Result wait_sample(ImuSample& out) override;
  LoopStats& loop_stats() override { return stats_; }

  std::uint64_t read_failures() const { return failures_.load(std::memory_order_relaxed); }
  const sensors::IioImu& device() const { return imu_; }

 private:
  sensors::IioImu imu_;
  std::vector<ImuSample> buf_;  // sized once
  std::size_t pos_ = 0, count_ = 0;
  int retry_sleep_ms_;
  LoopStats stats_;
  std::atomic<std::uint64_t> failures_{0};
};

}  // namespace rotahrs::daemon
