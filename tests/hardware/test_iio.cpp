// IIO IMU backend against fake sysfs trees and FIFOs fed with hand-packed
// records of the ADIS16475 (one device, be:s32 channels) and the ICM-42688
// (gyro and accel devices, be:s16 channels), and every failure the issue
// lists: partial reads, a device that vanishes, permission errors, a layout
// that does not match.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "sensors/iio_imu.hpp"
#include "sensors/iio_layout.hpp"
#include "sensors/iio_sysfs.hpp"
#include "tests/hardware/fake_iio.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using namespace rotahrs::sensors;
using namespace rotahrs::testing;

namespace {

IioImuSettings settings_for(const TempTree& t, const std::string& device) {
  IioImuSettings s;
  s.device = device;
  s.sysfs_root = t.root() / "sys";
  s.dev_root = t.root() / "dev";
  s.poll_timeout_ms = 0;  // tests never wait
  return s;
}

// Reads until n samples arrived or a bounded number of empty polls.
std::vector<ImuSample> read_n(IioImu& imu, std::size_t n) {
  std::vector<ImuSample> got;
  ImuSample buf[16];
  for (int i = 0; i < 100 && got.size() < n; ++i) {
    const IioReadResult r = imu.read(buf);
    got.insert(got.end(), buf, buf + r.samples);
  }
  return got;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const HardwareError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(IioScanType, ParsesTheKernelFormat) {
  const IioScanType a = parse_iio_scan_type("be:s32/32>>0", "f");
  EXPECT_TRUE(a.big_endian);
  EXPECT_TRUE(a.is_signed);
  EXPECT_EQ(a.bits, 32u);
  EXPECT_EQ(a.storage_bytes, 4u);
  EXPECT_EQ(a.shift, 0u);
  const IioScanType b = parse_iio_scan_type("le:u12/16>>4\n", "f");
  EXPECT_FALSE(b.big_endian);
  EXPECT_FALSE(b.is_signed);
  EXPECT_EQ(b.bits, 12u);
  EXPECT_EQ(b.storage_bytes, 2u);
  EXPECT_EQ(b.shift, 4u);
  EXPECT_EQ(parse_iio_scan_type("le:s64/64X1>>0", "f").storage_bytes, 8u);
  for (const char* bad : {"xx:s16/16>>0", "be:q16/16>>0", "be:s17/16>>0", "be:s16/24>>0", "be:s16/16X2>>0", "be:s16/16",
                          "be:s12/16>>5", "be:s16/16>>0junk", ""}) {
    const std::string e = error_of([&] { parse_iio_scan_type(bad, "/sys/x/in_accel_x_type"); });
    EXPECT_NE(e.find("/sys/x/in_accel_x_type"), std::string::npos) << bad << " -> " << e;
  }
}

TEST(IioDecode, EndiannessSignShiftAndMask) {
  const std::uint8_t be16[] = {0xFF, 0xFE};  // -2
  EXPECT_EQ(decode_iio_raw(parse_iio_scan_type("be:s16/16>>0", ""), be16), -2);
  EXPECT_EQ(decode_iio_raw(parse_iio_scan_type("be:u16/16>>0", ""), be16), 65534);
  // 12 bits left-justified in 16, little-endian, sign bit set: 0x800 = -2048.
  const std::uint8_t le12[] = {0x0F, 0x80};  // 0x800F >> 4 = 0x800, low nibble is noise
  EXPECT_EQ(decode_iio_raw(parse_iio_scan_type("le:s12/16>>4", ""), le12), -2048);
  EXPECT_EQ(decode_iio_raw(parse_iio_scan_type("le:u12/16>>4", ""), le12), 2048);
  const std::uint8_t be32[] = {0x80, 0x00, 0x00, 0x01};
  EXPECT_EQ(decode_iio_raw(parse_iio_scan_type("be:s32/32>>0", ""), be32), -2147483647);
  const std::uint8_t le64[] = {0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08};
  EXPECT_EQ(decode_iio_raw(parse_iio_scan_type("le:s64/64>>0", ""), le64), 0x0807060504030201);
}

TEST(IioLayout, EachElementAlignedToItsStorageSize) {
  std::vector<IioChannel> ch(3);
  ch[0] = {"in_timestamp", IioQuantity::kTimestamp, 5, parse_iio_scan_type("le:s64/64>>0", "")};
  ch[1] = {"in_temp", IioQuantity::kTemperature, 1, parse_iio_scan_type("be:s16/16>>0", "")};
  ch[2] = {"in_voltage0", IioQuantity::kOther, 0, parse_iio_scan_type("le:u8/8>>0", "")};
  const IioRecordLayout L = compute_iio_layout(ch, "scan");
  ASSERT_EQ(L.channels.size(), 3u);
  EXPECT_EQ(L.channels[0].name, "in_voltage0");
  EXPECT_EQ(L.channels[0].byte_offset, 0u);
  EXPECT_EQ(L.channels[1].byte_offset, 2u);  // u8, then s16 aligned to 2
  EXPECT_EQ(L.channels[2].byte_offset, 8u);  // s64 aligned to 8
  EXPECT_EQ(L.record_bytes, 16u);
  ch[1].index = 5;
  const std::string e = error_of([&] { compute_iio_layout(ch, "scan"); });
  EXPECT_NE(e.find("share scan index 5"), std::string::npos) << e;
}

TEST(IioImu, Adis16475SetupAndDecode) {
  TempTree t;
  const FakeIioDevice d = make_adis(t);
  IioImu imu(settings_for(t, "adis16475"));
  // What setup must have written.
  EXPECT_EQ(d.get("buffer/enable"), "1");
  EXPECT_EQ(d.get("buffer/length"), "2048");
  EXPECT_EQ(d.get("buffer/watermark"), "8");
  EXPECT_EQ(d.get("sampling_frequency"), "1000");
  EXPECT_EQ(d.get("current_timestamp_clock"), "monotonic");
  EXPECT_EQ(d.get("scan_elements/in_deltaangl_x_en"), "0");
  EXPECT_EQ(d.get("scan_elements/in_anglvel_x_en"), "1");
  EXPECT_EQ(d.get("scan_elements/in_timestamp_en"), "1");
  EXPECT_EQ(imu.gyro_device().layout.record_bytes, 40u) << imu.gyro_device().layout.describe();
  EXPECT_EQ(imu.gyro_device().sampling_frequency_hz, 1000.0);

  FifoWriter w(t.root() / d.node);
  ASSERT_GE(w.fd, 0);
  const std::int32_t g1[3] = {150000000, -2, 7}, a1[3] = {0, 1, -262144000};
  const std::int32_t g2[3] = {-150000000, 2147483647, -2147483647 - 1}, a2[3] = {5, -5, 262144000};
  std::vector<std::uint8_t> bytes = adis_record(g1, a1, 250, 1'000'000'123);
  const std::vector<std::uint8_t> second = adis_record(g2, a2, -40, 1'001'000'123);
  bytes.insert(bytes.end(), second.begin(), second.end());
  w.put(bytes);

  const std::vector<ImuSample> s = read_n(imu, 2);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].t_ns, 1'000'000'123);
  EXPECT_EQ(s[1].t_ns, 1'001'000'123);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(s[0].gyro_rad_s[i], g1[i] * kAdisGyroScale);
    EXPECT_DOUBLE_EQ(s[0].accel_m_s2[i], a1[i] * kAdisAccelScale);
    EXPECT_DOUBLE_EQ(s[1].gyro_rad_s[i], g2[i] * kAdisGyroScale);
    EXPECT_DOUBLE_EQ(s[1].accel_m_s2[i], a2[i] * kAdisAccelScale);
  }
  EXPECT_NEAR(s[0].gyro_rad_s.x(), 0.9987, 1e-12);  // 150e6 LSB: about 57 deg/s
  EXPECT_NEAR(s[0].accel_m_s2.z(), -9.8066, 1e-3);  // -1 g
  EXPECT_DOUBLE_EQ(s[0].temperature_degC, 250 * kAdisTempScale / 1000.0);
  EXPECT_DOUBLE_EQ(s[1].temperature_degC, -4.0);
}

TEST(IioImu, Icm42688SplitDevicesArePairedByTimestamp) {
  TempTree t;
  const auto chans = [](const char* kind) {
    return std::vector<Chan>{{std::string("in_") + kind + "_x", 0, "be:s16/16>>0"},
                             {std::string("in_") + kind + "_y", 1, "be:s16/16>>0"},
                             {std::string("in_") + kind + "_z", 2, "be:s16/16>>0"},
                             {"in_temp", 3, "be:s16/16>>0"},
                             {"in_timestamp", 4, "le:s64/64>>0"}};
  };
  const FakeIioDevice gyro(t, 0, "icm42688-gyro", chans("anglvel"));
  const FakeIioDevice accel(t, 1, "icm42688-accel", chans("accel"));
  gyro.attr("in_anglvel_scale", "0.001065264");  // +-2000 deg/s
  accel.attr("in_accel_scale", "0.004788403");   // +-16 g
  for (const FakeIioDevice* d : {&gyro, &accel}) {
    d->attr("in_temp_scale", "7.548309");  // milli-degC per LSB: 1/132.48 degC
    d->attr("in_temp_offset", "3312");     // 25 degC at raw 0
  }
  IioImuSettings s = settings_for(t, "icm42688-gyro");
  s.accel_device = "icm42688-accel";
  IioImu imu(s);
  EXPECT_EQ(imu.gyro_device().layout.record_bytes, 16u);
  ASSERT_NE(imu.accel_device(), nullptr);
  EXPECT_EQ(imu.accel_device()->layout.record_bytes, 16u);
  EXPECT_EQ(gyro.get("scan_elements/in_accel_x_en"), "");  // no such file on the gyro device

  const auto rec = [](std::int16_t x, std::int16_t y, std::int16_t z, std::int16_t temp, std::int64_t t_ns) {
    std::vector<std::uint8_t> b;
    for (std::int16_t v : {x, y, z, temp}) be(b, static_cast<std::uint16_t>(v), 2);
    le(b, static_cast<std::uint64_t>(t_ns), 8);
    return b;
  };
  FifoWriter wg(t.root() / gyro.node), wa(t.root() / accel.node);
  // Accel has one extra, early record with no gyro partner: dropped.
  std::vector<std::uint8_t> ga = rec(100, -200, 32767, 0, 5'000'000);
  const std::vector<std::uint8_t> gb = rec(-32768, 1, 0, 1000, 6'000'000);
  ga.insert(ga.end(), gb.begin(), gb.end());
  std::vector<std::uint8_t> aa = rec(9, 9, 9, 0, 4'000'000);
  for (const auto& r : {rec(0, 0, -2048, 0, 5'000'000), rec(2048, 0, 0, 1000, 6'000'000)})
    aa.insert(aa.end(), r.begin(), r.end());
  wg.put(ga);
  wa.put(aa);

  const std::vector<ImuSample> out = read_n(imu, 2);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(imu.unpaired_records(), 1u);
  EXPECT_EQ(out[0].t_ns, 5'000'000);
  EXPECT_DOUBLE_EQ(out[0].gyro_rad_s.x(), 100 * 0.001065264);
  EXPECT_DOUBLE_EQ(out[0].gyro_rad_s.y(), -200 * 0.001065264);
  EXPECT_DOUBLE_EQ(out[0].gyro_rad_s.z(), 32767 * 0.001065264);
  EXPECT_DOUBLE_EQ(out[0].accel_m_s2.z(), -2048 * 0.004788403);  // -1 g at +-16 g
  EXPECT_DOUBLE_EQ(out[0].temperature_degC, 3312 * 7.548309 / 1000.0);
  EXPECT_NEAR(out[0].temperature_degC, 25.0, 1e-4);
  EXPECT_EQ(out[1].t_ns, 6'000'000);
  EXPECT_DOUBLE_EQ(out[1].gyro_rad_s.x(), -32768 * 0.001065264);
  EXPECT_DOUBLE_EQ(out[1].accel_m_s2.x(), 2048 * 0.004788403);
  EXPECT_DOUBLE_EQ(out[1].temperature_degC, (1000 + 3312) * 7.548309 / 1000.0);
}

TEST(IioImu, PartialReadsKeepTheRestOfARecord) {
  TempTree t;
  const FakeIioDevice d = make_adis(t);
  IioImu imu(settings_for(t, "adis16475"));
  FifoWriter w(t.root() / d.node);
  const std::int32_t g[3] = {1, 2, 3}, a[3] = {4, 5, 6};
  std::vector<std::uint8_t> all;
  for (int k = 0; k < 3; ++k) {
    const auto r = adis_record(g, a, static_cast<std::int16_t>(k), 1000 + k);
    all.insert(all.end(), r.begin(), r.end());
  }
  // 1.5 records, then 1 byte, then the rest.
  const std::size_t cuts[] = {60, 61, all.size()};
  std::size_t sent = 0;
  std::vector<std::int64_t> times;
  ImuSample buf[4];
  for (std::size_t cut : cuts) {
    w.put(std::vector<std::uint8_t>(all.begin() + static_cast<std::ptrdiff_t>(sent),
                                    all.begin() + static_cast<std::ptrdiff_t>(cut)));
    sent = cut;
    for (int i = 0; i < 10; ++i) {
      const IioReadResult r = imu.read(buf);
      for (std::size_t j = 0; j < r.samples; ++j) times.push_back(buf[j].t_ns);
    }
    if (cut == 60 || cut == 61) {
      EXPECT_EQ(times.size(), 1u) << "after " << cut << " bytes";
    }
  }
  EXPECT_EQ(times, (std::vector<std::int64_t>{1000, 1001, 1002}));
}

TEST(IioImu, VanishedDeviceIsReportedNamingTheNode) {
  TempTree t;
  const FakeIioDevice d = make_adis(t);
  IioImu imu(settings_for(t, "adis16475"));
  {
    FifoWriter w(t.root() / d.node);
    const std::int32_t g[3] = {1, 2, 3}, a[3] = {4, 5, 6};
    w.put(adis_record(g, a, 0, 77));
  }  // writer closes: the device is gone
  ImuSample buf[4];
  IioReadResult r = imu.read(buf);
  ASSERT_EQ(r.status, IioStatus::kSamples);  // data before the loss still arrives
  EXPECT_EQ(buf[0].t_ns, 77);
  for (int i = 0; i < 5 && r.status != IioStatus::kVanished; ++i) r = imu.read(buf);
  ASSERT_EQ(r.status, IioStatus::kVanished);
  EXPECT_NE(imu.describe(r).find((t.root() / d.node).string()), std::string::npos) << imu.describe(r);
  EXPECT_NE(imu.describe(r).find("vanished"), std::string::npos);

  // And at setup: a device whose directory is gone.
  std::filesystem::remove_all(t.root() / "sys");
  const std::string e = error_of([&] { IioImu again(settings_for(t, "adis16475")); });
  EXPECT_NE(e.find("bus/iio/devices"), std::string::npos) << e;
}

TEST(IioImu, DeviceLookupNamesWhatWasFound) {
  TempTree t;
  make_adis(t, 3);
  const std::string e = error_of([&] { IioImu imu(settings_for(t, "icm42688-gyro")); });
  EXPECT_NE(e.find("no IIO device named 'icm42688-gyro'"), std::string::npos) << e;
  EXPECT_NE(e.find("adis16475"), std::string::npos) << e;
  // By path, too.
  EXPECT_NO_THROW(IioImu(settings_for(t, (t.root() / "sys/bus/iio/devices/iio:device3").string())));
}

TEST(IioImu, PermissionErrorsNameTheFile) {
  TempTree t;
  const FakeIioDevice d = make_adis(t);
  const IioImuSettings s = settings_for(t, "adis16475");
  // sysfs attributes not writable (no udev rule for the daemon's user).
  ::chmod((t.root() / d.dir / "buffer/enable").c_str(), 0444);
  const std::string e1 = rotahrs::testing::run_unprivileged([&] {
    IioImu imu(s);
    return std::string("no error");
  });
  EXPECT_NE(e1.find((t.root() / d.dir / "buffer/enable").string()), std::string::npos) << e1;
  EXPECT_NE(e1.find("Permission denied"), std::string::npos) << e1;

  // Attributes writable, device node not readable.
  for (const auto& e : std::filesystem::recursive_directory_iterator(t.root() / "sys")) {
    if (e.is_regular_file()) ::chmod(e.path().c_str(), 0666);
  }
  ::chmod((t.root() / d.node).c_str(), 0200);
  const std::string e2 = rotahrs::testing::run_unprivileged([&] {
    IioImu imu(s);
    return std::string("no error");
  });
  EXPECT_NE(e2.find((t.root() / d.node).string()), std::string::npos) << e2;
  EXPECT_NE(e2.find("Permission denied"), std::string::npos) << e2;
}

TEST(IioImu, MismatchedLayoutsAreRefusedNamingTheFile) {
  {
    TempTree t;
    std::vector<Chan> c = adis_channels();
    c.erase(c.begin() + 2);  // no in_anglvel_z
    FakeIioDevice d(t, 0, "adis16475", c);
    d.attr("in_anglvel_scale", "1");
    d.attr("in_accel_scale", "1");
    d.attr("in_temp0_scale", "1");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475")); });
    EXPECT_NE(e.find((t.root() / d.dir / "scan_elements").string()), std::string::npos) << e;
    EXPECT_NE(e.find("no in_anglvel_z channel"), std::string::npos) << e;
    EXPECT_EQ(d.get("buffer/enable"), "0");  // left disabled
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t);
    IioImuSettings s = settings_for(t, "adis16475");
    s.expected_record_bytes = 32;  // e.g. a config written for 16-bit channels
    const std::string e = error_of([&] { IioImu imu(s); });
    EXPECT_NE(e.find("record is 40 bytes, expected 32"), std::string::npos) << e;
    EXPECT_EQ(d.get("buffer/enable"), "0");
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t);
    d.attr("scan_elements/in_accel_y_type", "be:s32/31>>0");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475")); });
    EXPECT_NE(e.find((t.root() / d.dir / "scan_elements/in_accel_y_type").string()), std::string::npos) << e;
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t);
    d.attr("scan_elements/in_accel_y_index", "3");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475")); });
    EXPECT_NE(e.find("in_accel_x and in_accel_y share scan index 3"), std::string::npos) << e;
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t);
    std::filesystem::remove(t.root() / d.dir / "in_accel_scale");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475")); });
    EXPECT_NE(e.find("no scale for channel in_accel_x"), std::string::npos) << e;
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t);
    d.attr("scan_elements/in_anglvel_y_index", "one");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475")); });
    EXPECT_NE(e.find("in_anglvel_y_index: expected an integer, found 'one'"), std::string::npos) << e;
  }
}
