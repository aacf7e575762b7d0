#pragma once
// IMU through the Linux IIO buffered interface: finds the device under a
// configurable sysfs root, enables the gyro, accelerometer, temperature and
// timestamp scan elements (and disables every other one, so the record is
// exactly what we decode), sets rate, buffer length, watermark and the
// monotonic timestamp clock, then reads packed records from the device node
// with poll().
//
// Drivers that put gyro and accelerometer on one IIO device (ADIS1647x) use
// `device` only; drivers that split them (InvenSense ICM-426xx:
// "icm42688-gyro" and "icm42688-accel") also set `accel_device`, and the
// reader pairs the two streams by timestamp.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/samples.hpp"
#include "sensors/iio_layout.hpp"

namespace rotahrs::sensors {

struct IioImuSettings {
  // IIO device name (contents of .../iio:deviceN/name, e.g. "adis16475",
  // "icm42688-gyro") or an absolute sysfs directory of the device.
  std::string device = "adis16475";
  // Second device for drivers that split gyro and accel; empty = none.
  std::string accel_device;
  std::filesystem::path sysfs_root = "/sys";  // devices under <root>/bus/iio/devices
  std::filesystem::path dev_root = "/dev";    // device nodes <dev_root>/iio:deviceN
  double sampling_frequency_hz = 1000.0;      // written to sampling_frequency; 0 = leave as is
  unsigned buffer_length = 2048;              // kernel buffer, records (buffer/length)
  unsigned watermark = 8;                     // records per wake-up (buffer/watermark); 0 = leave
  std::string timestamp_clock = "monotonic";  // current_timestamp_clock; empty = leave
  int poll_timeout_ms = 100;                  // read() returns kTimeout after this
  // Refuse to start unless a device's record has this many bytes; 0 = any.
  // A guard against a kernel or driver update silently changing the layout.
  std::size_t expected_record_bytes = 0;
  std::size_t read_chunk_records = 64;  // user-space buffer per device, records
};

enum class IioStatus {
  kSamples,    // samples > 0 were decoded
  kTimeout,    // nothing within poll_timeout_ms
  kVanished,   // device node closed or removed (unbound driver, unplugged)
  kReadError,  // read() or poll() failed; error_number says why
};

struct IioReadResult {
  IioStatus status = IioStatus::kTimeout;
  std::size_t samples = 0;
  int error_number = 0;  // errno for kReadError
};

// One IIO device: its sysfs directory, node, layout and a read buffer.
struct IioDeviceInfo {
  std::filesystem::path sysfs_dir;
  std::filesystem::path node;
  IioRecordLayout layout;
  double sampling_frequency_hz = 0.0;  // read back after setting
};

// Finds <sysfs_root>/bus/iio/devices/iio:deviceN whose `name` is `name_or_dir`
// (or returns the directory itself if absolute). Throws HardwareError naming
// the directory searched and the names found.
std::filesystem::path find_iio_device(const std::filesystem::path& sysfs_root, const std::string& name_or_dir);

class IioImu {
 public:
  // Sets up and enables the buffers and opens the nodes. Throws HardwareError
  // naming the file at fault.
  explicit IioImu(IioImuSettings settings);
  // Disables the buffers (best effort) and closes the nodes.
  ~IioImu();
  IioImu(const IioImu&) = delete;
  IioImu& operator=(const IioImu&) = delete;

  // Waits up to poll_timeout_ms for records and decodes complete ones into
  // out (partial records stay buffered for the next call). Real-time safe: no
  // allocation, logging or exceptions; blocks only in poll().
  IioReadResult read(std::span<ImuSample> out);

  // A message for a non-kSamples result naming the device node (allocates:
  // call it off the real-time thread).
  std::string describe(const IioReadResult& r) const;

  const IioDeviceInfo& gyro_device() const { return streams_[0].info; }
  const IioDeviceInfo* accel_device() const { return streams_.size() > 1 ? &streams_[1].info : nullptr; }
  // Records dropped because no partner with a close timestamp arrived
  // (split devices only).
  std::uint64_t unpaired_records() const { return unpaired_; }

 private:
  struct Stream {
    IioDeviceInfo info;
    int fd = -1;
    std::vector<std::uint8_t> buf;  // sized once at setup
    std::size_t fill = 0;
    std::vector<ImuSample> pending;  // decoded, awaiting a partner (split)
    std::size_t pending_count = 0;
  };

  void shutdown();
  void setup_stream(Stream& s, const std::string& name_or_dir, bool want_gyro, bool want_accel);
  IioStatus pull(Stream& s, short revents, int& error_number);
  std::size_t decode_into(Stream& s, std::span<ImuSample> out);
  std::size_t pair(std::span<ImuSample> out);
  std::size_t drain(std::span<ImuSample> out);

  IioImuSettings settings_;
  std::vector<Stream> streams_;
  std::int64_t pair_tolerance_ns_ = 0;
  std::uint64_t unpaired_ = 0;
  std::size_t vanished_stream_ = 0;
};

}  // namespace rotahrs::sensors
