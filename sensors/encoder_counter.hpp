#pragma once
// Hardware quadrature decoder through the Linux counter subsystem (eQEP,
// STM32 timers, Intel QEP, 104-QUAD-8, ...): reads countN/count from sysfs.
// What is checked at setup, and why, is in docs/hardware.md "Encoders"
// (facts from Linux 6.12.122 drivers/counter/ with file:line).
#include <sys/types.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "sensors/encoder_scale.hpp"

namespace rotahrs::sensors {

// The one system call on the read path, replaceable so tests can show what
// the kernel does after an unbind (ENODEV from the open attribute).
struct CounterSyscalls {
  ssize_t (*pread)(int fd, void* buf, std::size_t n, off_t offset) = ::pread;
};

struct CounterEncoderSettings {
  std::filesystem::path sysfs_root = "/sys";  // counters under <root>/bus/counter/devices
  std::string counter = "counter0";           // device directory name, or an absolute sysfs path
  unsigned count_index = 0;                   // which countN of the device
  std::string function = "quadrature x4";     // countN/function; written only if it differs; empty = leave
  // countN/ceiling, the highest count before the counter wraps to 0 (counts):
  // written when non-zero and different, then read back; 0 = leave as the
  // driver has it (ti-eqep never sets it, so it is whatever the boot left).
  std::uint64_t ceiling = 0;
  bool enable = true;  // set countN/enable to 1 when the file exists, and read it back
  EncoderScale scale;
  CounterSyscalls syscalls;
};

struct CounterRead {
  bool ok = false;
  std::int64_t count = 0;  // unwrapped across the counter's ceiling
  int error_number = 0;    // errno when !ok (0: unparsable contents); ENODEV: the counter is gone
};

class CounterEncoder {
 public:
  // Checks and configures countN (function, synapse actions, count mode,
  // floor, ceiling, enable) and opens countN/count. Throws HardwareError
  // naming the file at fault.
  explicit CounterEncoder(CounterEncoderSettings settings);
  ~CounterEncoder();
  CounterEncoder(const CounterEncoder&) = delete;
  CounterEncoder& operator=(const CounterEncoder&) = delete;

  // Real-time safe: one pread() of the attribute, no allocation.
  CounterRead read();
  double angle_rad(std::int64_t count) const { return settings_.scale.angle_rad(count); }
  const std::filesystem::path& count_file() const { return count_file_; }
  std::uint64_t ceiling() const { return ceiling_; }
  std::string describe(const CounterRead& r) const;

 private:
  void set_function(const std::filesystem::path& count_dir) const;
  void check_synapses(const std::filesystem::path& count_dir) const;
  void check_range(const std::filesystem::path& count_dir) const;
  void set_ceiling(const std::filesystem::path& count_dir);
  void set_enable(const std::filesystem::path& count_dir) const;

  CounterEncoderSettings settings_;
  std::filesystem::path count_file_;
  int fd_ = -1;
  std::uint64_t ceiling_ = UINT64_MAX;  // the counter wraps to 0 above this (modulus ceiling + 1)
  bool have_previous_ = false;
  std::uint64_t previous_raw_ = 0;
  std::int64_t count_ = 0;
};

}  // namespace rotahrs::sensors
