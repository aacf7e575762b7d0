#pragma once
// Backend imu.backend = "iio": sensors::IioImu behind ImuSource. IioImu reads
// records in chunks; this hands them out one at a time, stamped at the
// source (the IIO timestamp channel, CLOCK_MONOTONIC with the default
// imu.iio.timestamp_clock).
//
// A device that vanishes (driver unbound, sensor unplugged) comes back as a
// new IIO device, often under another iio:deviceN, so its old node stays
// dead: it must be found and set up again. That allocates and writes sysfs,
// which the IMU thread must not, so the two threads hand the device over:
// - the IMU thread, on a vanish, retires its device to `retired_` and waits
//   (paced at the poll timeout) for one in `fresh_`;
// - housekeeping (maintain()) closes the retired one, then tries a new setup
//   every kReopenInterval until one succeeds, and leaves it in `fresh_`.
// Each slot has one writer and one reader. Housekeeping sets up a device only
// for a vanish it has not answered yet (vanishes_ against answered_), never
// while the IMU thread holds one: a flag read twice could not tell that.
#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "daemon/rt.hpp"
#include "sensors/iio_imu.hpp"

namespace rotahrs::daemon {

class IioImuSource : public ImuSource {
 public:
  // How often housekeeping tries to set a vanished device up again: a
  // rebound driver shows its sysfs tree and node within a second, and a
  // failed attempt costs a directory scan.
  static constexpr std::chrono::milliseconds kReopenInterval{1000};

  // Sets the device up (sensors::HardwareError naming the file at fault).
  explicit IioImuSource(const ImuSettings& s);
  ~IioImuSource() override;
  IioImuSource(const IioImuSource&) = delete;
  IioImuSource& operator=(const IioImuSource&) = delete;

  // Real-time safe. A timeout, a read error or a vanished device returns
  // kNone (the estimator then reports the IMU stale); errors are counted.
  Result wait_sample(ImuSample& out) override;
  LoopStats& loop_stats() override { return stats_; }
  Health health() const override;
  // Logs a vanish naming the node, sets the device up again when it returns
  // (a failed attempt logged when its reason changes), logs the setup found.
  void maintain() override;

  std::uint64_t read_failures() const { return failures_.load(std::memory_order_relaxed); }

 private:
  void pace_retry() const;

  sensors::IioImuSettings settings_;
  std::unique_ptr<sensors::IioImu> imu_;            // the IMU thread's; null while vanished
  std::atomic<sensors::IioImu*> retired_{nullptr};  // IMU thread -> housekeeping: vanished, to close
  std::atomic<sensors::IioImu*> fresh_{nullptr};    // housekeeping -> IMU thread: set up again
  std::atomic<std::uint64_t> vanishes_{0};          // IMU thread: devices retired
  std::atomic<std::uint64_t> reconnects_{0};        // IMU thread: devices taken back
  std::vector<ImuSample> buf_;                      // sized once
  std::size_t pos_ = 0, count_ = 0;
  LoopStats stats_;
  std::atomic<std::uint64_t> failures_{0};
  // Housekeeping's own.
  std::uint64_t answered_ = 0;  // vanishes a device was set up for
  std::chrono::steady_clock::time_point next_attempt_{};
  std::string last_setup_error_;
};

}  // namespace rotahrs::daemon
