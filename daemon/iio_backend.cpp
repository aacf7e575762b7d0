#include "daemon/iio_backend.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

namespace rotahrs::daemon {

IioImuSource::IioImuSource(const ImuSettings& s)
    : settings_(s.iio),
      imu_(std::make_unique<sensors::IioImu>(settings_)),
      buf_(std::max<std::size_t>(settings_.read_chunk_records, 1)) {
  // The variant, trigger, rate and scales found: the first thing to check on
  // a new board (docs/hardware.md, bring-up).
  spdlog::info("IMU: {}", imu_->describe_setup());
}

IioImuSource::~IioImuSource() {
  delete retired_.exchange(nullptr);
  delete fresh_.exchange(nullptr);
}

void IioImuSource::pace_retry() const {
  // A dead node would return at once: pace the retries at the poll timeout.
  const int ms = settings_.poll_timeout_ms;
  const timespec ts{ms / 1000, static_cast<long>(ms % 1000) * 1'000'000};
  nanosleep(&ts, nullptr);
}

ImuSource::Result IioImuSource::wait_sample(ImuSample& out) {
  if (pos_ < count_) {
    out = buf_[pos_++];
    return Result::kSample;
  }
  // Counted on every path: the systemd watchdog sees a thread that waits
  // for its device as alive.
  stats_.iterations.fetch_add(1, std::memory_order_relaxed);
  if (!imu_) {
    sensors::IioImu* back = fresh_.exchange(nullptr, std::memory_order_acquire);
    if (back == nullptr) {
      pace_retry();
      return Result::kNone;
    }
    imu_.reset(back);  // frees nothing: the retired device went to housekeeping
    reconnects_.fetch_add(1, std::memory_order_release);
  }
  const sensors::IioReadResult r = imu_->read(buf_);
  switch (r.status) {
    case sensors::IioStatus::kSamples:
      count_ = r.samples;
      pos_ = 0;
      out = buf_[pos_++];
      return Result::kSample;
    case sensors::IioStatus::kTimeout:
      return Result::kNone;
    case sensors::IioStatus::kVanished:
      failures_.fetch_add(1, std::memory_order_relaxed);
      // Before the count: housekeeping that sees the count finds the device to close.
      retired_.store(imu_.release(), std::memory_order_release);
      vanishes_.fetch_add(1, std::memory_order_release);
      return Result::kNone;
    case sensors::IioStatus::kReadError:
      failures_.fetch_add(1, std::memory_order_relaxed);
      pace_retry();
      return Result::kNone;
  }
  return Result::kNone;
}

ImuSource::Health IioImuSource::health() const {
  const std::uint64_t back = reconnects_.load(std::memory_order_acquire);
  return {vanishes_.load(std::memory_order_acquire) > back, back};
}

void IioImuSource::maintain() {
  const std::uint64_t vanishes = vanishes_.load(std::memory_order_acquire);
  if (vanishes == answered_) return;  // holding a device, or one handed over and not yet taken
  if (std::unique_ptr<sensors::IioImu> gone{retired_.exchange(nullptr, std::memory_order_acquire)}) {
    spdlog::error("IMU: {}; setting it up again every {} ms until it returns",
                  gone->describe(sensors::IioReadResult{sensors::IioStatus::kVanished, 0, 0}), kReopenInterval.count());
    // Closed before a new setup: the driver may come back under the same iio:deviceN.
    gone.reset();
    next_attempt_ = std::chrono::steady_clock::now() + kReopenInterval;
    last_setup_error_.clear();
  }
  const auto now = std::chrono::steady_clock::now();
  if (now < next_attempt_) return;
  next_attempt_ = now + kReopenInterval;
  try {
    auto back = std::make_unique<sensors::IioImu>(settings_);
    spdlog::info("IMU back: {}", back->describe_setup());
    fresh_.store(back.release(), std::memory_order_release);
    answered_ = vanishes;
  } catch (const std::exception& e) {
    if (e.what() != last_setup_error_) {
      last_setup_error_ = e.what();
      spdlog::warn("IMU not back yet: {}", last_setup_error_);
    }
  }
}

}  // namespace rotahrs::daemon
