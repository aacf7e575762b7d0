// imu.backend = "iio" end to end: a daemon configuration pointed at a fake
// ADIS16475 sysfs tree and FIFO node, the IMU source taken from
// make_backends as the daemon takes it, fed hand-packed records. Truth: the
// raw counts times the driver's scales, and the timestamp channel.
#include <gtest/gtest.h>

#include "daemon/backend_factory.hpp"
#include "daemon/config.hpp"
#include "daemon/iio_backend.hpp"
#include "motor/scheme.hpp"
#include "tests/hardware/fake_iio.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;
using namespace rotahrs::testing;

TEST(IioBackend, DaemonImuSourceDeliversTheDecodedRecordsStampedByTheTimestampChannel) {
  TempTree t;
  const FakeIioDevice dev = make_adis(t);
  const DaemonConfig cfg = parse_config(
      "[imu]\nbackend = \"iio\"\nrate_hz = 200.0\n[imu.iio]\ndevice = \"adis16475\"\n"
      "sysfs_root = \"" +
          (t.root() / "sys").string() +
          "\"\n"
          "dev_root = \"" +
          (t.root() / "dev").string() +
          "\"\n"
          "sampling_frequency_hz = 200.0\nwatermark = 4\nexpected_record_bytes = 40\n"
          "poll_timeout_ms = 20\nread_chunk_records = 8\n",
      "iio-test.toml");
  const motor::Sequencer seq(motor::RotaryScheme::paper16(cfg.motor.step_duration_s));
  const std::unique_ptr<SimWorld> world = make_sim_world(cfg, seq, 0);  // the simulated table's
  const Backends b = make_backends(cfg, world.get(), 0);
  ASSERT_NE(dynamic_cast<IioImuSource*>(b.imu.get()), nullptr);
  EXPECT_FALSE(b.simulated);
  // What the daemon's settings made the device setup write.
  EXPECT_EQ(dev.get("sampling_frequency"), "200");
  EXPECT_EQ(dev.get("buffer/watermark"), "4");
  EXPECT_EQ(dev.get("buffer/enable"), "1");
  EXPECT_EQ(dev.get("scan_elements/in_deltaangl_x_en"), "0");

  // 20 records, 5 ms apart (more than one read chunk), with counts that
  // differ per record and channel, negative ones included.
  constexpr int kRecords = 20;
  constexpr std::int64_t kT0Ns = 5'000'000'017;
  const auto gyro = [](int k, int i) { return static_cast<std::int32_t>((k + 1) * 1'000'003 * (i == 1 ? -1 : 1) + i); };
  const auto accel = [](int k, int i) {
    return static_cast<std::int32_t>(i == 2 ? -262'144'000 + k : 1'000 * k - 7 * i);
  };
  const auto temp = [](int k) { return static_cast<std::int16_t>(250 - 3 * k); };
  FifoWriter w(t.root() / dev.node);
  ASSERT_GE(w.fd, 0);
  std::vector<std::uint8_t> bytes;
  for (int k = 0; k < kRecords; ++k) {
    const std::int32_t g[3] = {gyro(k, 0), gyro(k, 1), gyro(k, 2)}, a[3] = {accel(k, 0), accel(k, 1), accel(k, 2)};
    const std::vector<std::uint8_t> r = adis_record(g, a, temp(k), kT0Ns + k * 5'000'000);
    bytes.insert(bytes.end(), r.begin(), r.end());
  }
  w.put(bytes);

  std::vector<ImuSample> got;
  for (int calls = 0; calls < 200 && got.size() < kRecords; ++calls) {  // bounded: 200 x 20 ms timeouts at most
    ImuSample s;
    const ImuSource::Result r = b.imu->wait_sample(s);
    ASSERT_NE(r, ImuSource::Result::kStop);
    if (r == ImuSource::Result::kSample) got.push_back(s);
  }
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kRecords));
  for (int k = 0; k < kRecords; ++k) {
    EXPECT_EQ(got[k].t_ns, kT0Ns + k * 5'000'000) << k;
    for (int i = 0; i < 3; ++i) {
      EXPECT_DOUBLE_EQ(got[k].gyro_rad_s[i], gyro(k, i) * kAdisGyroScale) << k << " " << i;
      EXPECT_DOUBLE_EQ(got[k].accel_m_s2[i], accel(k, i) * kAdisAccelScale) << k << " " << i;
    }
    EXPECT_DOUBLE_EQ(got[k].temperature_degC, temp(k) * kAdisTempScale / 1000.0) << k;
  }
  EXPECT_EQ(dynamic_cast<IioImuSource&>(*b.imu).read_failures(), 0u);
  // Nothing more queued: the source times out instead of inventing samples.
  ImuSample extra;
  EXPECT_EQ(b.imu->wait_sample(extra), ImuSource::Result::kNone);
}

TEST(IioBackend, ALayoutOtherThanExpectedFailsTheStartNamingTheDevice) {
  TempTree t;
  const FakeIioDevice dev = make_adis(t);
  const DaemonConfig cfg = parse_config(
      "[imu]\nbackend = \"iio\"\n[imu.iio]\ndevice = \"adis16475\"\n"
      "sysfs_root = \"" +
          (t.root() / "sys").string() +
          "\"\n"
          "dev_root = \"" +
          (t.root() / "dev").string() + "\"\nexpected_record_bytes = 48\n",
      "iio-test.toml");
  const motor::Sequencer seq(motor::RotaryScheme::paper16(cfg.motor.step_duration_s));
  const std::unique_ptr<SimWorld> world = make_sim_world(cfg, seq, 0);
  try {
    make_backends(cfg, world.get(), 0);
    FAIL() << "accepted a 40-byte record where 48 were expected";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("iio:device0"), std::string::npos) << e.what();
  }
}
