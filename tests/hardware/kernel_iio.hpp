#pragma once
// IIO sysfs trees and buffer records as the Linux drivers produce them,
// written from the kernel source, not from rotahrs: Debian linux-source-6.12
// (6.12.118-1~deb12u1). Each fact cites the file and line it comes from;
// paths are under drivers/iio/ unless they start otherwise.
//
// The printed scales are computed here the way the kernel computes them (its
// integer macros and print formats), so the fixture, not the code under
// test, decides what "0.000000006" is.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/hardware/fake_iio.hpp"
#include "tests/hardware/temp_tree.hpp"

namespace rotahrs::testing::kernel {

// include/linux/iio/iio.h:914-915 (the driver's pi is 3.14159).
constexpr std::uint64_t rad_to_degree(std::uint64_t rad) { return (rad * 18000000ULL + 314159ULL / 2) / 314159ULL; }
// include/linux/iio/iio.h:931.
constexpr std::uint64_t m_s_2_to_g(std::uint64_t ms2) { return (ms2 * 100000ULL + 980665ULL / 2) / 980665ULL; }

// IIO_VAL_FRACTIONAL, positive: industrialio-core.c:668-675, "%d.%09u" of
// val * 1e9 / val2 truncated.
inline std::string fractional(std::int64_t val, std::int64_t val2) {
  const std::int64_t tmp2 = val * 1000000000LL / val2;
  char b[40];
  std::snprintf(b, sizeof b, "%d.%09u", static_cast<int>(tmp2 / 1000000000LL),
                static_cast<unsigned>(tmp2 % 1000000000LL));
  return b;
}
// IIO_VAL_INT_PLUS_MICRO, positive: industrialio-core.c:653-659.
inline std::string int_plus_micro(int val, int val2) {
  char b[40];
  std::snprintf(b, sizeof b, "%d.%06u", val, static_cast<unsigned>(val2));
  return b;
}
// IIO_VAL_INT_PLUS_NANO, positive: industrialio-core.c:661-666.
inline std::string int_plus_nano(int val, int val2) {
  char b[40];
  std::snprintf(b, sizeof b, "%d.%09u", val, static_cast<unsigned>(val2));
  return b;
}

// ---------------------------------------------------------------- ADIS ----

struct AdisVariant {
  const char* name;            // imu/adis16475.c chip_info .name
  std::uint32_t gyro_lsb_dps;  // gyro_max_scale = IIO_RAD_TO_DEGREE(<this> << 16)
  std::uint32_t accel_lsb_g;   // accel_max_scale = IIO_M_S_2_TO_G(<this> << 16), accel_max_val = 1
  bool delta_scan_elements;    // adis16477_channels (deltas buffered, timestamp 13)
  // ADIS1650x but 16501: accel_max_val = <this> m/s^2, accel_max_scale =
  // 32000 << 16 (:1153-1154); accel_lsb_g is then unused.
  std::uint32_t accel_max_m_s2 = 0;
};
// imu/adis16475.c:899-909 (adis16470: 10, 800, adis16475_channels),
// :937-947 (adis16475-2: 40, 4000, adis16475_channels),
// :995-1005 (adis16477-2: 40, 800, adis16477_channels).
constexpr AdisVariant kAdis16470{"adis16470", 10, 800, false};
constexpr AdisVariant kAdis16475_2{"adis16475-2", 40, 4000, false};
constexpr AdisVariant kAdis16477_2{"adis16477-2", 40, 800, true};
// :1212-1221 (adis16505-2: 40, accel_max_val 78, 32000 << 16,
// adis16477_channels), :1149-1158 (adis16500: 10, 392).
constexpr AdisVariant kAdis16505_2{"adis16505-2", 40, 0, true, 78};
constexpr AdisVariant kAdis16500{"adis16500", 10, 0, true, 392};

inline std::string adis_gyro_scale(const AdisVariant& v) {
  // imu/adis16475.c:590-593: val = gyro_max_val = 1, val2 = gyro_max_scale.
  return fractional(1, static_cast<std::int64_t>(rad_to_degree(static_cast<std::uint64_t>(v.gyro_lsb_dps) << 16)));
}
inline std::string adis_accel_scale(const AdisVariant& v) {
  // imu/adis16475.c:594-597: val = accel_max_val, val2 = accel_max_scale.
  if (v.accel_max_m_s2 != 0) return fractional(v.accel_max_m_s2, std::int64_t{32000} << 16);
  return fractional(1, static_cast<std::int64_t>(m_s_2_to_g(static_cast<std::uint64_t>(v.accel_lsb_g) << 16)));
}

inline std::vector<Chan> adis_channels(const AdisVariant& v) {
  // imu/adis16475.c:661-683 ADIS16475_MOD_CHAN: 's', realbits 32, storage 32,
  // IIO_BE -> "be:s32/32>>0" (industrialio-buffer.c:434-439); scan indices
  // from the enum at :146-160 (gyro x..z 0-2, accel 3-5, temp 6).
  std::vector<Chan> c = {{"in_anglvel_x", 0, "be:s32/32>>0"},
                         {"in_anglvel_y", 1, "be:s32/32>>0"},
                         {"in_anglvel_z", 2, "be:s32/32>>0"},
                         {"in_accel_x", 3, "be:s32/32>>0"},
                         {"in_accel_y", 4, "be:s32/32>>0"},
                         {"in_accel_z", 5, "be:s32/32>>0"},
                         // :691-709 ADIS16475_TEMP_CHANNEL: indexed channel 0, be:s16/16.
                         {"in_temp0", 6, "be:s16/16>>0"}};
  if (v.delta_scan_elements) {
    // :743-758 adis16477_channels: deltas at 7-12 (ADIS16475_DELTANG_CHAN),
    // IIO_CHAN_SOFT_TIMESTAMP(13). Left enabled by a previous user: setup
    // must switch them off or the layout changes.
    const char* d[] = {"in_deltaangl_x",     "in_deltaangl_y",     "in_deltaangl_z",
                       "in_deltavelocity_x", "in_deltavelocity_y", "in_deltavelocity_z"};
    for (int i = 0; i < 6; ++i) c.push_back({d[i], 7 + i, "be:s32/32>>0", true});
    c.push_back({"in_timestamp", 13, "le:s64/64>>0"});
  } else {
    // :760-775 adis16475_channels: deltas are *_NO_SCAN (scan_index -1, no
    // scan element, industrialio-buffer.c:2140), IIO_CHAN_SOFT_TIMESTAMP(7);
    // include/linux/iio/iio.h IIO_CHAN_SOFT_TIMESTAMP: 's', 64/64, IIO_CPU ->
    // "le" on a little-endian board (industrialio-buffer.c:418-423).
    c.push_back({"in_timestamp", 7, "le:s64/64>>0"});
  }
  return c;
}

// An ADIS device iio:device<n> and its data-ready trigger as trigger<trig_n>.
inline FakeIioDevice make_adis(const TempTree& t, const AdisVariant& v, int n = 0, int trig_n = 0,
                               bool register_trigger = true) {
  FakeIioDevice d(t, n, v.name, adis_channels(v));
  d.attr("in_anglvel_scale", adis_gyro_scale(v));  // shared_by_type (:668)
  d.attr("in_accel_scale", adis_accel_scale(v));
  d.attr("in_temp0_scale", "100");  // :598-600 IIO_VAL_INT temp_scale 100 (milli-degC), "%d" (core.c:648-649)
  // :626-633 IIO_VAL_INT_PLUS_MICRO of the rate in mHz; int_clk 2000 Hz (:909).
  d.attr("sampling_frequency", int_plus_micro(2000, 0));
  // industrialio-trigger.c:414-422: empty until someone writes it; the
  // driver never does (imu/adis_trigger.c:70-104 registers only).
  t.write(d.dir + "/trigger/current_trigger", "");
  if (register_trigger) {
    // imu/adis_trigger.c:74-76 "%s-dev%d" (name, iio_device_id);
    // industrialio-trigger.c:77 "trigger%d", :55 prints "%s\n".
    const std::string trig = "sys/bus/iio/devices/trigger" + std::to_string(trig_n);
    t.write(trig + "/name", std::string(v.name) + "-dev" + std::to_string(n) + "\n");
  }
  return d;
}

// One record with gyro, accel, temp and timestamp enabled, deltas off:
// imu/adis16475.c:1593-1650 fills __be16 data[] in scan order, gyro/accel
// as upper then lower 16 bits (:1620-1624; lower 0 without burst32, :1640),
// temp one __be16 with no pad while no delta channel is on (:1600-1610);
// iio_push_to_buffers_with_timestamp (include/linux/iio/buffer.h) puts the
// s64 timestamp at the last 8-aligned slot: 6*4 + 2 -> 32, 40 bytes.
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

// ----------------------------------------------------------- ICM-426xx ----

struct IcmChip {
  const char* name;        // imu/inv_icm42600/inv_icm42600_core.c chip .name
  const char* gyro_scale;  // the printed IIO_VAL_INT_PLUS_NANO of the set range
  const char* accel_scale;
  const char* gyro_scale_available;
  const char* accel_scale_available;
};
// inv_icm42600_core.c:172 "icm42688", :157 "icm42605"; both use
// inv_icm42600_gyro_scale (inv_icm42600_gyro.c:193-218, selected at :762-770)
// and inv_icm42600_accel_scale (inv_icm42600_accel.c:297-310). Set here:
// +-2000 deg/s (0.001065264) and +-16 g (0.004788403); the 42605 at
// +-250 deg/s (0.000133158) and +-2 g (0.000598550).
constexpr const char* kIcmGyroAvail =
    "0.001065264 0.000532632 0.000266316 0.000133158 0.000066579 0.000033290 0.000016645 0.000008322";
constexpr const char* kIcmAccelAvail = "0.004788403 0.002394202 0.001197101 0.000598550";
constexpr IcmChip kIcm42688{"icm42688", "0.001065264", "0.004788403", kIcmGyroAvail, kIcmAccelAvail};
constexpr IcmChip kIcm42605{"icm42605", "0.000133158", "0.000598550", kIcmGyroAvail, kIcmAccelAvail};

// inv_icm42600_gyro.c:293-310 (IIO_VAL_INT_PLUS_MICRO pairs, listed by
// industrialio-core.c:777-800 joined with single spaces).
constexpr const char* kIcmGyroRates =
    "12.500000 25.000000 50.000000 100.000000 200.000000 1000.000000 2000.000000 4000.000000";
// inv_icm42600_accel.c:377-400.
constexpr const char* kIcmAccelRates =
    "1.562500 3.125000 6.250000 12.500000 25.000000 50.000000 100.000000 200.000000 1000.000000 2000.000000 "
    "4000.000000";

// The gyro ("<chip>-gyro", inv_icm42600_gyro.c:753) or accel
// ("<chip>-accel", inv_icm42600_accel.c:847) device of one chip.
inline FakeIioDevice make_icm(const TempTree& t, const IcmChip& c, bool gyro, int n) {
  const std::string kind = gyro ? "anglvel" : "accel";
  // inv_icm42600_gyro.c:23-47: 's', 16/16, IIO_BE; scan indices :50-56
  // (x, y, z, temp, timestamp); inv_icm42600_temp.h:11-24: temp has no
  // endianness (IIO_CPU -> "le", industrialio-buffer.c:418-423).
  const std::vector<Chan> chans = {{"in_" + kind + "_x", 0, "be:s16/16>>0"},
                                   {"in_" + kind + "_y", 1, "be:s16/16>>0"},
                                   {"in_" + kind + "_z", 2, "be:s16/16>>0"},
                                   {"in_temp", 3, "le:s16/16>>0"},
                                   {"in_timestamp", 4, "le:s64/64>>0"}};
  FakeIioDevice d(t, n, std::string(c.name).append(gyro ? "-gyro" : "-accel"), chans);
  d.attr("in_" + kind + "_scale", gyro ? c.gyro_scale : c.accel_scale);
  d.attr("in_" + kind + "_scale_available", gyro ? c.gyro_scale_available : c.accel_scale_available);
  d.attr("in_temp_scale", int_plus_micro(7, 548309));  // inv_icm42600_temp.c:80-83
  d.attr("in_temp_offset", "3312");                    // inv_icm42600_temp.c:84-86
  d.attr("sampling_frequency", int_plus_micro(1000, 0));
  d.attr("sampling_frequency_available", gyro ? kIcmGyroRates : kIcmAccelRates);
  // No trigger folder: kfifo buffer, no INDIO_ALL_TRIGGERED_MODES
  // (industrialio-core.c:2069-2070).
  return d;
}

// inv_icm42600_gyro.c:78-82 struct inv_icm42600_gyro_buffer: 3 x __be16
// (inv_icm42600_buffer.h:49-53), s16 temp = FIFO 8-bit temp * 64
// (inv_icm42600_gyro.c:836), aligned s64 timestamp: 16 bytes.
inline std::vector<std::uint8_t> icm_record(std::int16_t x, std::int16_t y, std::int16_t z, std::int8_t fifo_temp,
                                            std::int64_t t_ns) {
  std::vector<std::uint8_t> b;
  for (std::int16_t v : {x, y, z}) be(b, static_cast<std::uint16_t>(v), 2);
  le(b, static_cast<std::uint16_t>(static_cast<std::int16_t>(fifo_temp * 64)), 2);
  le(b, static_cast<std::uint64_t>(t_ns), 8);
  return b;
}

}  // namespace rotahrs::testing::kernel
