// IIO IMU backend against sysfs trees and records laid out as the kernel's
// drivers make them (tests/hardware/kernel_iio.hpp, from Linux 6.12.118):
// ADIS16470, ADIS16475-2, ADIS16477-2 (one device, be:s32 channels, a
// data-ready trigger to select), ICM-42688-P and ICM-42605 (gyro and accel
// devices, be:s16 channels, listed rates only), and every failure issue 16
// lists: no trigger, the bare family name, 9-decimal scales, an unbind that
// poll() does not report, ADIS1657x without timestamps; plus partial reads,
// permission errors and layouts that do not match. Truth for the decoded
// values: the datasheet sensitivities, computed here, not the code's table.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "sensors/iio_imu.hpp"
#include "sensors/iio_layout.hpp"
#include "sensors/iio_parts.hpp"
#include "sensors/iio_sysfs.hpp"
#include "tests/hardware/fake_iio.hpp"
#include "tests/hardware/kernel_iio.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using namespace rotahrs::sensors;
using namespace rotahrs::testing;
using namespace rotahrs::testing::kernel;

namespace {

IioImuSettings settings_for(const TempTree& t, const std::string& device) {
  IioImuSettings s;
  s.device = device;
  s.sysfs_root = t.root() / "sys";
  s.dev_root = t.root() / "dev";
  s.poll_timeout_ms = 0;  // tests never wait
  return s;
}

IioImuSettings split_settings_for(const TempTree& t, const IcmChip& chip) {
  IioImuSettings s = settings_for(t, std::string(chip.name).append("-gyro"));
  s.accel_device = std::string(chip.name).append("-accel");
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

// Datasheet truth: rad/s and m/s^2 per LSB of a 32-bit ADIS channel
// (16-bit sensitivity << 16), per LSB of a 16-bit ICM channel.
double adis_gyro_truth(const AdisVariant& v) { return std::numbers::pi / 180.0 / (v.gyro_lsb_dps * 65536.0); }
double adis_accel_truth(const AdisVariant& v) {
  if (v.accel_max_m_s2 != 0) return v.accel_max_m_s2 / (32000.0 * 65536.0);
  return 9.80665 / (v.accel_lsb_g * 65536.0);
}

void expect_rel(double got, double truth, double rel, const std::string& what) {
  EXPECT_LE(std::abs(got - truth), rel * std::abs(truth)) << what << ": " << got << " vs " << truth;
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

TEST(IioParts, EveryTabledAdisVariantMatchesWhatItsDriverPrints) {
  // gyro_max_scale / accel_max_scale of each chip_info entry in
  // drivers/iio/imu/adis16475.c (6.12.118), as IIO_RAD_TO_DEGREE(x << 16)
  // and IIO_M_S_2_TO_G(y << 16): the line of .name, x, y.
  const AdisVariant all[] = {
      {"adis16470", 10, 800, false},       // :899
      {"adis16475-1", 160, 4000, false},   // :918
      {"adis16475-2", 40, 4000, false},    // :937
      {"adis16475-3", 10, 4000, false},    // :956
      {"adis16477-1", 160, 800, true},     // :975
      {"adis16477-2", 40, 800, true},      // :995
      {"adis16477-3", 10, 800, true},      // :1015
      {"adis16465-1", 160, 4000, false},   // :1035
      {"adis16465-2", 40, 4000, false},    // :1054
      {"adis16465-3", 10, 4000, false},    // :1073
      {"adis16467-1", 160, 800, false},    // :1092
      {"adis16467-2", 40, 800, false},     // :1111
      {"adis16467-3", 10, 800, false},     // :1130
      {"adis16500", 10, 0, true, 392},     // :1149, accel_max_val 392 over 32000 << 16
      {"adis16501", 40, 800, true},        // :1170
      {"adis16505-1", 160, 0, true, 78},   // :1191
      {"adis16505-2", 40, 0, true, 78},    // :1212
      {"adis16505-3", 10, 0, true, 78},    // :1233
      {"adis16507-1", 160, 0, true, 392},  // :1254
      {"adis16507-2", 40, 0, true, 392},   // :1275
      {"adis16507-3", 10, 0, true, 392},   // :1296
  };
  for (const AdisVariant& v : all) {
    const IioPart* p = find_iio_part(v.name);
    ASSERT_NE(p, nullptr) << v.name;
    EXPECT_TRUE(p->data_ready_trigger) << v.name;
    expect_rel(iio_full_precision_scale(p->gyro_lsb_per_dps, std::numbers::pi / 180.0, adis_gyro_scale(v)),
               adis_gyro_truth(v), 1e-12, v.name);
    expect_rel(iio_full_precision_scale(p->accel_lsb_per_g, 9.80665, adis_accel_scale(v)), adis_accel_truth(v), 1e-12,
               v.name);
  }
  EXPECT_EQ(find_iio_part("adis16475"), nullptr);  // no such kernel name
  EXPECT_EQ(find_iio_part("icm42688-gyro")->name, "icm42688");
  EXPECT_EQ(find_iio_part("icm42686-accel")->name, "icm42686");
  EXPECT_EQ(find_iio_part("adis16575-2"), nullptr);
  EXPECT_NE(iio_part_refusal("adis16575-2"), nullptr);
}

TEST(IioImu, Adis16475_2StartsOnItsTriggerAndDecodesToTrueUnits) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  // What the kernel prints: one significant digit of 6.658e-9 (9.9 % low).
  ASSERT_EQ(d.get("in_anglvel_scale"), "0.000000006");
  ASSERT_EQ(d.get("in_accel_scale"), "0.000000037");
  IioImu imu(settings_for(t, "adis16475-2"));
  EXPECT_EQ(imu.gyro_device().name, "adis16475-2");
  EXPECT_EQ(imu.gyro_device().part, "adis16475-2");
  // Selected and read back before the buffer was enabled.
  EXPECT_EQ(d.get("trigger/current_trigger"), "adis16475-2-dev0");
  EXPECT_EQ(imu.gyro_device().trigger, "adis16475-2-dev0");
  EXPECT_EQ(d.get("buffer/enable"), "1");
  EXPECT_EQ(d.get("buffer/length"), "2048");
  EXPECT_EQ(d.get("buffer/watermark"), "8");
  EXPECT_EQ(d.get("sampling_frequency"), "1000");  // no _available list: written as asked
  EXPECT_EQ(d.get("current_timestamp_clock"), "monotonic");
  EXPECT_EQ(d.get("scan_elements/in_anglvel_x_en"), "1");
  EXPECT_EQ(d.get("scan_elements/in_temp0_en"), "1");
  EXPECT_EQ(d.get("scan_elements/in_timestamp_en"), "1");
  EXPECT_EQ(imu.gyro_device().layout.record_bytes, 40u) << imu.gyro_device().layout.describe();
  const std::string setup = imu.describe_setup();
  EXPECT_NE(setup.find("adis16475-2"), std::string::npos) << setup;
  EXPECT_NE(setup.find("trigger adis16475-2-dev0"), std::string::npos) << setup;
  EXPECT_NE(setup.find("(sysfs 0.000000006)"), std::string::npos) << setup;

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
  const double gs = adis_gyro_truth(kAdis16475_2), as = adis_accel_truth(kAdis16475_2);
  for (int i = 0; i < 3; ++i) {
    expect_rel(s[0].gyro_rad_s[i], g1[i] * gs, 1e-9, "gyro 0");
    expect_rel(s[0].accel_m_s2[i], a1[i] * as, 1e-9, "accel 0");
    expect_rel(s[1].gyro_rad_s[i], g2[i] * gs, 1e-9, "gyro 1");
    expect_rel(s[1].accel_m_s2[i], a2[i] * as, 1e-9, "accel 1");
  }
  // 150e6 LSB at 40 LSB/(deg/s) << 16 is 57.22 deg/s; -262144000 LSB is -1 g.
  expect_rel(s[0].gyro_rad_s.x(), 150e6 / (40.0 * 65536.0) * std::numbers::pi / 180.0, 1e-12, "57 deg/s");
  expect_rel(s[0].accel_m_s2.z(), -9.80665, 1e-12, "-1 g");
  EXPECT_DOUBLE_EQ(s[0].temperature_degC, 25.0);  // 250 LSB x 0.1 degC
  EXPECT_DOUBLE_EQ(s[1].temperature_degC, -4.0);
}

TEST(IioImu, Adis16470_16477_2And1650xStartWithTheirOwnLayouts) {
  for (const AdisVariant* v : {&kAdis16470, &kAdis16477_2, &kAdis16505_2, &kAdis16500}) {
    TempTree t;
    // Device 2 and trigger 1: the trigger is named after the device's id.
    const FakeIioDevice d = make_adis(t, *v, 2, 1);
    IioImu imu(settings_for(t, v->name));
    EXPECT_EQ(d.get("trigger/current_trigger"), std::string(v->name) + "-dev2");
    EXPECT_EQ(imu.gyro_device().layout.record_bytes, 40u) << v->name;
    if (v->delta_scan_elements) {
      EXPECT_EQ(d.get("scan_elements/in_deltaangl_x_en"), "0");  // were on before
      EXPECT_EQ(d.get("scan_elements/in_deltavelocity_z_en"), "0");
    }
    FifoWriter w(t.root() / d.node);
    const std::int32_t g[3] = {1 << 20, -(1 << 22), 3}, a[3] = {-7, 1 << 24, 100000};
    w.put(adis_record(g, a, 0, 42));
    const std::vector<ImuSample> s = read_n(imu, 1);
    ASSERT_EQ(s.size(), 1u) << v->name;
    for (int i = 0; i < 3; ++i) {
      expect_rel(s[0].gyro_rad_s[i], g[i] * adis_gyro_truth(*v), 1e-9, v->name);
      expect_rel(s[0].accel_m_s2[i], a[i] * adis_accel_truth(*v), 1e-9, v->name);
    }
  }
}

TEST(IioImu, TheBareFamilyNameFailsNamingTheVariantFound) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475")); });
  EXPECT_NE(e.find("no IIO device named 'adis16475' (found: adis16475-2)"), std::string::npos) << e;
  EXPECT_NE(e.find("use 'adis16475-2' or 'adis16475*'"), std::string::npos) << e;
  EXPECT_EQ(d.get("buffer/enable"), "0");
}

TEST(IioImu, AFamilyPrefixFindsTheOneVariantAndRefusesTwo) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2, 0, 0);
  {
    IioImu imu(settings_for(t, "adis1647*"));  // the default
    EXPECT_EQ(imu.gyro_device().name, "adis16475-2");
    EXPECT_EQ(d.get("trigger/current_trigger"), "adis16475-2-dev0");
  }
  EXPECT_EQ(IioImuSettings{}.device, "adis1647*");
  make_adis(t, kAdis16477_2, 1, 1);
  const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis1647*")); });
  EXPECT_NE(e.find("'adis1647*' matches more than one IIO device"), std::string::npos) << e;
  EXPECT_NE(e.find("adis16475-2 (iio:device0)"), std::string::npos) << e;
  EXPECT_NE(e.find("adis16477-2 (iio:device1)"), std::string::npos) << e;
  const std::string none = error_of([&] { IioImu imu(settings_for(t, "icm426*")); });
  EXPECT_NE(none.find("no IIO device matching 'icm426*'"), std::string::npos) << none;
}

TEST(IioImu, AMissingTriggerFailsNamingIt) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2, 0, 0, /*register_trigger=*/false);
  t.write("sys/bus/iio/devices/trigger3/name", "sysfstrig0\n");
  const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475-2")); });
  EXPECT_NE(e.find("no IIO trigger named 'adis16475-2-dev0' for adis16475-2 (triggers found: sysfstrig0)"),
            std::string::npos)
      << e;
  EXPECT_EQ(d.get("buffer/enable"), "0");
}

TEST(IioImu, ATriggerThatDoesNotReadBackFails) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  // The kernel takes an unknown name and clears the trigger
  // (industrialio-trigger.c:455-473): writes vanish, reads are empty.
  const std::filesystem::path cur = t.root() / d.dir / "trigger/current_trigger";
  std::filesystem::remove(cur);
  std::filesystem::create_symlink("/dev/null", cur);
  const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475-2")); });
  EXPECT_NE(e.find("current_trigger: reads '' after writing 'adis16475-2-dev0'"), std::string::npos) << e;
}

TEST(IioImu, TheTriggerKeyOverridesOrLeavesIt) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  t.write("sys/bus/iio/devices/trigger1/name", "hrtimer-imu\n");
  IioImuSettings s = settings_for(t, "adis16475-2");
  s.trigger = "hrtimer-imu";
  {
    IioImu imu(s);
    EXPECT_EQ(d.get("trigger/current_trigger"), "hrtimer-imu");
  }
  // "none" leaves what is there, which must be some trigger: with none the
  // kernel refuses to start the buffer (industrialio-buffer.c:938-955).
  s.trigger = "none";
  {
    IioImu imu(s);
    EXPECT_EQ(imu.gyro_device().trigger, "hrtimer-imu");
  }
  d.attr("trigger/current_trigger", "");
  const std::string e = error_of([&] { IioImu imu(s); });
  EXPECT_NE(e.find("current_trigger: no trigger selected for adis16475-2, the buffer cannot start"), std::string::npos)
      << e;
  EXPECT_NE(e.find("hrtimer-imu"), std::string::npos) << e;
}

TEST(IioImu, AScaleOfAnotherRangeIsRefusedNamingTheFile) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  // What an adis16475-1 (160 LSB/(deg/s)) would print: not this part.
  d.attr("in_anglvel_scale", adis_gyro_scale({"adis16475-1", 160, 4000, false}));
  const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475-2")); });
  EXPECT_NE(e.find((t.root() / d.dir / "in_anglvel_scale").string() + ": reads '0.000000001'"), std::string::npos) << e;
  EXPECT_NE(e.find("matches no range of adis16475-2"), std::string::npos) << e;
  EXPECT_NE(e.find("adis16475.c:937"), std::string::npos) << e;
}

TEST(IioImu, PartsWithoutTimestampOrTableAreRefused) {
  {
    TempTree t;
    // imu/adis16475.c:777-791 adis16575_channels: no timestamp channel.
    std::vector<Chan> c = adis_channels(kAdis16475_2);
    c.pop_back();
    FakeIioDevice d(t, 0, "adis16575-2", c);
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16575-2")); });
    EXPECT_NE(e.find("'adis16575-2': the kernel's adis16475 driver gives ADIS1657x parts no timestamp channel"),
              std::string::npos)
        << e;
  }
  {
    TempTree t;
    // An ADIS of the other driver (imu/adis16480.c:1746), untabled.
    FakeIioDevice d(t, 0, "adis16495-1", adis_channels(kAdis16477_2));
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16495-1")); });
    EXPECT_NE(e.find("'adis16495-1': no full-precision scale is tabled"), std::string::npos) << e;
  }
  {
    // A driver rotahrs has not checked: its scale is used as printed, but
    // only with enough digits to be right to 1e-5.
    TempTree t;
    FakeIioDevice d(t, 0, "someimu", adis_channels(kAdis16475_2));
    d.attr("in_anglvel_scale", "0.000000006");
    d.attr("in_accel_scale", "0.000000037");
    d.attr("in_temp0_scale", "100");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "someimu")); });
    EXPECT_NE(e.find("in_accel_scale: reads '0.000000037': too few digits"), std::string::npos) << e;
    d.attr("in_anglvel_scale", "0.001065264");
    d.attr("in_accel_scale", "0.004788403");
    IioImu imu(settings_for(t, "someimu"));
    EXPECT_EQ(imu.gyro_device().gyro_scale, 0.001065264);
    EXPECT_EQ(imu.gyro_device().part, "");
  }
}

namespace {

// The kernel after an unbind: poll() times out with no event
// (industrialio-buffer.c:283-284), read() fails with ENODEV (:153-154).
std::atomic<bool> g_unbound{false};
ssize_t unbindable_read(int fd, void* buf, std::size_t n) {
  if (g_unbound.load()) {
    errno = ENODEV;
    return -1;
  }
  return ::read(fd, buf, n);
}
int unbindable_poll(pollfd* fds, nfds_t n, int timeout_ms) {
  if (g_unbound.load()) {
    for (nfds_t i = 0; i < n; ++i) fds[i].revents = 0;
    return 0;
  }
  return ::poll(fds, n, timeout_ms);
}

}  // namespace

TEST(IioImu, AnUnbindThatPollDoesNotReportIsSeenAtTheFirstTimeout) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  IioImuSettings s = settings_for(t, "adis16475-2");
  s.syscalls.read = unbindable_read;
  s.syscalls.poll = unbindable_poll;
  g_unbound = false;
  IioImu imu(s);
  FifoWriter w(t.root() / d.node);  // stays open: no EOF to see
  const std::int32_t g[3] = {1, 2, 3}, a[3] = {4, 5, 6};
  w.put(adis_record(g, a, 0, 77));
  ASSERT_EQ(read_n(imu, 1).size(), 1u);
  ImuSample buf[4];
  EXPECT_EQ(imu.read(buf).status, IioStatus::kTimeout);  // bound, nothing queued
  g_unbound = true;
  const IioReadResult r = imu.read(buf);  // one poll timeout, then the probe
  g_unbound = false;
  ASSERT_EQ(r.status, IioStatus::kVanished);
  EXPECT_NE(imu.describe(r).find((t.root() / d.node).string()), std::string::npos) << imu.describe(r);
  EXPECT_NE(imu.describe(r).find("vanished"), std::string::npos) << imu.describe(r);
}

TEST(IioImu, Icm42688SplitDevicesArePairedByTimestamp) {
  TempTree t;
  const FakeIioDevice gyro = make_icm(t, kIcm42688, true, 0);
  const FakeIioDevice accel = make_icm(t, kIcm42688, false, 1);
  IioImu imu(split_settings_for(t, kIcm42688));
  EXPECT_EQ(imu.gyro_device().part, "icm42688");
  EXPECT_EQ(imu.gyro_device().trigger, "");  // no trigger folder, none needed
  EXPECT_EQ(imu.gyro_device().layout.record_bytes, 16u);
  ASSERT_NE(imu.accel_device(), nullptr);
  EXPECT_EQ(imu.accel_device()->layout.record_bytes, 16u);
  // 1000 Hz is listed: written as the kernel lists it.
  EXPECT_EQ(gyro.get("sampling_frequency"), "1000.000000");
  EXPECT_EQ(accel.get("sampling_frequency"), "1000.000000");
  EXPECT_EQ(gyro.get("scan_elements/in_accel_x_en"), "");  // no such file on the gyro device

  FifoWriter wg(t.root() / gyro.node), wa(t.root() / accel.node);
  // Accel has one extra, early record with no gyro partner: dropped.
  std::vector<std::uint8_t> ga = icm_record(100, -200, 32767, 0, 5'000'000);
  const std::vector<std::uint8_t> gb = icm_record(-32768 + 1, 1, 0, 10, 6'000'000);
  ga.insert(ga.end(), gb.begin(), gb.end());
  std::vector<std::uint8_t> aa = icm_record(9, 9, 9, 0, 4'000'000);
  for (const auto& r : {icm_record(0, 0, -2048, 0, 5'000'000), icm_record(2048, 0, 0, 10, 6'000'000)})
    aa.insert(aa.end(), r.begin(), r.end());
  wg.put(ga);
  wa.put(aa);

  const std::vector<ImuSample> out = read_n(imu, 2);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(imu.unpaired_records(), 1u);
  // Datasheet: +-2000 deg/s and +-16 g over 16 bits.
  const double gs = 2000.0 / 32768.0 * std::numbers::pi / 180.0, as = 16.0 * 9.80665 / 32768.0;
  EXPECT_EQ(out[0].t_ns, 5'000'000);
  expect_rel(out[0].gyro_rad_s.x(), 100 * gs, 1e-12, "gx");
  expect_rel(out[0].gyro_rad_s.y(), -200 * gs, 1e-12, "gy");
  expect_rel(out[0].gyro_rad_s.z(), 32767 * gs, 1e-12, "gz");
  expect_rel(out[0].accel_m_s2.z(), -9.80665, 1e-12, "-1 g at +-16 g");
  // Temperature: le, FIFO byte * 64, (raw + 3312) * 7.548309 milli-degC.
  EXPECT_NEAR(out[0].temperature_degC, 25.0, 1e-4);
  EXPECT_DOUBLE_EQ(out[1].temperature_degC, (640 + 3312) * 7.548309 / 1000.0);
  EXPECT_NEAR(out[1].temperature_degC, 25.0 + 640 / 132.48, 1e-4);  // inv_icm42600_temp.c:73
  EXPECT_EQ(out[1].t_ns, 6'000'000);
  expect_rel(out[1].gyro_rad_s.x(), -32767 * gs, 1e-12, "gx 1");
  expect_rel(out[1].accel_m_s2.x(), 2048 * as, 1e-12, "ax 1");
}

TEST(IioImu, Icm42605RatesComeFromTheListAndScalesFromItsRange) {
  TempTree t;
  const FakeIioDevice gyro = make_icm(t, kIcm42605, true, 0);
  const FakeIioDevice accel = make_icm(t, kIcm42605, false, 1);
  IioImuSettings s = split_settings_for(t, kIcm42605);
  s.sampling_frequency_hz = 180.0;  // not listed: the kernel would say EINVAL
  IioImu imu(s);
  EXPECT_EQ(gyro.get("sampling_frequency"), "200.000000");
  EXPECT_EQ(accel.get("sampling_frequency"), "200.000000");
  EXPECT_EQ(imu.gyro_device().sampling_frequency_hz, 200.0);
  expect_rel(imu.gyro_device().gyro_scale, 250.0 / 32768.0 * std::numbers::pi / 180.0, 1e-12, "+-250 deg/s");
  expect_rel(imu.accel_device()->accel_scale, 2.0 * 9.80665 / 32768.0, 1e-12, "+-2 g");
  // The accelerometer lists 1.5625 Hz, the gyro does not.
  s.sampling_frequency_hz = 1.0;
  IioImu slow(s);
  EXPECT_EQ(gyro.get("sampling_frequency"), "12.500000");
  EXPECT_EQ(accel.get("sampling_frequency"), "1.562500");
  // A scale outside the chip's ranges.
  gyro.attr("in_anglvel_scale", "0.001000000");
  const std::string e = error_of([&] { IioImu bad(s); });
  EXPECT_NE(e.find("in_anglvel_scale: reads '0.001000000', which matches no range of icm42605"), std::string::npos)
      << e;
}

TEST(IioImu, PartialReadsKeepTheRestOfARecord) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  IioImu imu(settings_for(t, "adis16475-2"));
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
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  IioImu imu(settings_for(t, "adis16475-2"));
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
  const std::string e = error_of([&] { IioImu again(settings_for(t, "adis16475-2")); });
  EXPECT_NE(e.find("bus/iio/devices"), std::string::npos) << e;
}

TEST(IioImu, DeviceLookupNamesWhatWasFound) {
  TempTree t;
  make_adis(t, kAdis16475_2, 3);
  const std::string e = error_of([&] { IioImu imu(settings_for(t, "icm42688-gyro")); });
  EXPECT_NE(e.find("no IIO device named 'icm42688-gyro'"), std::string::npos) << e;
  EXPECT_NE(e.find("adis16475-2"), std::string::npos) << e;
  // By path, too.
  EXPECT_NO_THROW(IioImu(settings_for(t, (t.root() / "sys/bus/iio/devices/iio:device3").string())));
}

TEST(IioImu, PermissionErrorsNameTheFile) {
  TempTree t;
  const FakeIioDevice d = make_adis(t, kAdis16475_2);
  const IioImuSettings s = settings_for(t, "adis16475-2");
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
    std::vector<Chan> c = adis_channels(kAdis16475_2);
    c.erase(c.begin() + 2);  // no in_anglvel_z
    FakeIioDevice d(t, 0, "someimu", c);
    d.attr("in_anglvel_scale", "1");
    d.attr("in_accel_scale", "1");
    d.attr("in_temp0_scale", "1");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "someimu")); });
    EXPECT_NE(e.find((t.root() / d.dir / "scan_elements").string()), std::string::npos) << e;
    EXPECT_NE(e.find("no in_anglvel_z channel"), std::string::npos) << e;
    EXPECT_EQ(d.get("buffer/enable"), "0");  // left disabled
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t, kAdis16475_2);
    IioImuSettings s = settings_for(t, "adis16475-2");
    s.expected_record_bytes = 32;  // e.g. a config written for 16-bit channels
    const std::string e = error_of([&] { IioImu imu(s); });
    EXPECT_NE(e.find("record is 40 bytes, expected 32"), std::string::npos) << e;
    EXPECT_EQ(d.get("buffer/enable"), "0");
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t, kAdis16475_2);
    d.attr("scan_elements/in_accel_y_type", "be:s32/31>>0");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475-2")); });
    EXPECT_NE(e.find((t.root() / d.dir / "scan_elements/in_accel_y_type").string()), std::string::npos) << e;
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t, kAdis16475_2);
    d.attr("scan_elements/in_accel_y_index", "3");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475-2")); });
    EXPECT_NE(e.find("in_accel_x and in_accel_y share scan index 3"), std::string::npos) << e;
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t, kAdis16475_2);
    std::filesystem::remove(t.root() / d.dir / "in_accel_scale");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475-2")); });
    EXPECT_NE(e.find("no scale for channel in_accel_x"), std::string::npos) << e;
  }
  {
    TempTree t;
    const FakeIioDevice d = make_adis(t, kAdis16475_2);
    d.attr("scan_elements/in_anglvel_y_index", "one");
    const std::string e = error_of([&] { IioImu imu(settings_for(t, "adis16475-2")); });
    EXPECT_NE(e.find("in_anglvel_y_index: expected an integer, found 'one'"), std::string::npos) << e;
  }
}
