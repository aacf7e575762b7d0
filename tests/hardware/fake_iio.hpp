#pragma once
// A fake IIO device for tests: the sysfs directory as the kernel lays it out,
// a FIFO as its node, and hand-packed ADIS16475 records (tests/hardware,
// tests/daemon).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/hardware/temp_tree.hpp"

namespace rotahrs::testing {

struct Chan {
  std::string name;
  int index;
  std::string type;
  bool enabled_before = false;  // what the tree says before setup
};

// One IIO device directory as the kernel lays it out, plus its node (a FIFO).
struct FakeIioDevice {
  const TempTree& tree;
  std::string dir;   // relative: sys/bus/iio/devices/iio:deviceN
  std::string node;  // relative: dev/iio:deviceN

  FakeIioDevice(const TempTree& t, int n, const std::string& name, const std::vector<Chan>& chans) : tree(t) {
    dir = "sys/bus/iio/devices/iio:device" + std::to_string(n);
    node = "dev/iio:device" + std::to_string(n);
    tree.write(dir + "/name", name + "\n");
    tree.write(dir + "/sampling_frequency", "2000\n");
    tree.write(dir + "/current_timestamp_clock", "realtime\n");
    tree.write(dir + "/buffer/enable", "0\n");
    tree.write(dir + "/buffer/length", "1\n");
    tree.write(dir + "/buffer/watermark", "1\n");
    for (const Chan& c : chans) {
      tree.write(dir + "/scan_elements/" + c.name + "_en", c.enabled_before ? "1\n" : "0\n");
      tree.write(dir + "/scan_elements/" + c.name + "_index", std::to_string(c.index) + "\n");
      tree.write(dir + "/scan_elements/" + c.name + "_type", c.type + "\n");
    }
    std::filesystem::create_directories(tree.root() / "dev");
    if (::mkfifo((tree.root() / node).c_str(), 0644) != 0) throw std::runtime_error("mkfifo");
  }
  void attr(const std::string& rel, const std::string& v) const { tree.write(dir + "/" + rel, v + "\n"); }
  std::string get(const std::string& rel) const { return tree.read(dir + "/" + rel); }
};

// Writer end of a device FIFO (open after the reader, as the kernel's
// buffer would already be there).
struct FifoWriter {
  int fd = -1;
  explicit FifoWriter(const std::filesystem::path& p) { fd = ::open(p.c_str(), O_WRONLY | O_NONBLOCK); }
  ~FifoWriter() { close(); }
  void close() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
  void put(const std::vector<std::uint8_t>& b) const {
    ASSERT_EQ(::write(fd, b.data(), b.size()), static_cast<ssize_t>(b.size()));
  }
};

inline void be(std::vector<std::uint8_t>& b, std::uint64_t v, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void le(std::vector<std::uint8_t>& b, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void pad(std::vector<std::uint8_t>& b, std::size_t n) { b.insert(b.end(), n, 0xEE); }

// Scales as the drivers report them (ADIS16475-2: 40 LSB/(deg/s) and
// 0.25 mg per 16-bit LSB, 32-bit channels add 16 bits; 0.1 degC/LSB).
constexpr double kAdisGyroScale = 0.000000006658;
constexpr double kAdisAccelScale = 0.000000037407;
constexpr double kAdisTempScale = 100.0;  // milli-degC per LSB

inline std::vector<Chan> adis_channels() {
  std::vector<Chan> c = {{"in_anglvel_x", 0, "be:s32/32>>0"}, {"in_anglvel_y", 1, "be:s32/32>>0"},
                         {"in_anglvel_z", 2, "be:s32/32>>0"}, {"in_accel_x", 3, "be:s32/32>>0"},
                         {"in_accel_y", 4, "be:s32/32>>0"},   {"in_accel_z", 5, "be:s32/32>>0"},
                         {"in_temp0", 6, "be:s16/16>>0"},     {"in_timestamp", 13, "le:s64/64>>0"}};
  // Delta-angle channels exist and are enabled by a previous user: setup
  // must switch them off or the record layout changes.
  for (int i = 0; i < 3; ++i) c.push_back({std::string("in_deltaangl_") + "xyz"[i], 7 + i, "be:s32/32>>0", true});
  return c;
}

inline FakeIioDevice make_adis(const TempTree& t, int n = 0) {
  FakeIioDevice d(t, n, "adis16475", adis_channels());
  d.attr("in_anglvel_scale", "0.000000006658");
  d.attr("in_accel_scale", "0.000000037407");
  d.attr("in_temp0_scale", "100");
  return d;
}

// ADIS16475 record: 6 x be32, be16 temp, pad to 8, le64 timestamp = 40 bytes.
inline std::vector<std::uint8_t> adis_record(const std::int32_t g[3], const std::int32_t a[3], std::int16_t temp,
                                             std::int64_t t_ns) {
  std::vector<std::uint8_t> b;
  for (int i = 0; i < 3; ++i) be(b, static_cast<std::uint32_t>(g[i]), 4);
  for (int i = 0; i < 3; ++i) be(b, static_cast<std::uint32_t>(a[i]), 4);
  be(b, static_cast<std::uint16_t>(temp), 2);
  pad(b, 6);
  le(b, static_cast<std::uint64_t>(t_ns), 8);
  return b;
}

}  // namespace rotahrs::testing
