// imu.backend = "iio" end to end: a daemon configuration pointed at an
// ADIS16475-2 sysfs tree as the kernel makes it (tests/hardware/kernel_iio.hpp)
// and a FIFO node, the IMU source taken from make_backends as the daemon
// takes it, fed records packed as the driver packs them. Truth: the raw
// counts times the datasheet sensitivities, and the timestamp channel.
// Also an unbind and a rebind, played as the kernel plays them, under the
// source alone and under the whole daemon.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#include <cmath>
#include <numbers>
#include "daemon/backend_factory.hpp"
#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "daemon/iio_backend.hpp"
#include "daemon/rt.hpp"
#include "motor/scheme.hpp"

#include "tests/daemon/daemon_test_config.hpp"
#include "tests/daemon/daemon_wait.hpp"
#include "tests/hardware/fake_iio.hpp"
#include "tests/hardware/kernel_iio.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;
using namespace rotahrs::testing;
using namespace rotahrs::testing::kernel;

TEST(IioBackend, DaemonImuSourceDeliversTheDecodedRecordsStampedByTheTimestampChannel) {
  TempTree t;
  const FakeIioDevice dev = make_adis(t, kAdis16475_2);
  const DaemonConfig cfg = parse_config(
      "[imu]\nbackend = \"iio\"\nrate_hz = 200.0\n[imu.iio]\ndevice = \"adis16475-2\"\n"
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
  EXPECT_EQ(dev.get("trigger/current_trigger"), "adis16475-2-dev0");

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
      // ADIS16475-2 datasheet: 40 LSB/(deg/s), 4000 LSB/g, << 16 in 32 bits.
      const double g_truth = gyro(k, i) * (std::numbers::pi / 180.0) / (40.0 * 65536.0);
      const double a_truth = accel(k, i) * 9.80665 / (4000.0 * 65536.0);
      EXPECT_LE(std::abs(got[k].gyro_rad_s[i] - g_truth), 1e-9 * std::abs(g_truth)) << k << " " << i;
      EXPECT_LE(std::abs(got[k].accel_m_s2[i] - a_truth), 1e-9 * std::abs(a_truth)) << k << " " << i;
    }
    EXPECT_DOUBLE_EQ(got[k].temperature_degC, temp(k) * 0.1) << k;
  }
  EXPECT_EQ(dynamic_cast<IioImuSource&>(*b.imu).read_failures(), 0u);
  // Nothing more queued: the source times out instead of inventing samples.
  ImuSample extra;
  EXPECT_EQ(b.imu->wait_sample(extra), ImuSource::Result::kNone);
}

TEST(IioBackend, ALayoutOtherThanExpectedFailsTheStartNamingTheDevice) {
  TempTree t;
  const FakeIioDevice dev = make_adis(t, kAdis16475_2);
  const DaemonConfig cfg = parse_config(
      "[imu]\nbackend = \"iio\"\n[imu.iio]\ndevice = \"adis16475-2\"\n"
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

namespace {

DaemonConfig iio_config(const TempTree& t, const std::string& device_line) {
  return parse_config("[imu]\nbackend = \"iio\"\n[imu.iio]\n" + device_line + "sysfs_root = \"" +
                          (t.root() / "sys").string() + "\"\ndev_root = \"" + (t.root() / "dev").string() +
                          "\"\npoll_timeout_ms = 1\n",
                      "iio-test.toml");
}

std::string start_error(const DaemonConfig& cfg) {
  const motor::Sequencer seq(motor::RotaryScheme::paper16(cfg.motor.step_duration_s));
  const std::unique_ptr<SimWorld> world = make_sim_world(cfg, seq, 0);
  try {
    make_backends(cfg, world.get(), 0);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "started";
}

std::atomic<bool> g_unbound{false};
ssize_t unbindable_read(int fd, void* buf, std::size_t n) {
  if (!g_unbound.load()) return ::read(fd, buf, n);
  errno = ENODEV;  // industrialio-buffer.c:153-154 after an unbind
  return -1;
}
int unbindable_poll(pollfd* fds, nfds_t n, int timeout_ms) {
  if (!g_unbound.load()) return ::poll(fds, n, timeout_ms);
  for (nfds_t i = 0; i < n; ++i) fds[i].revents = 0;
  return 0;  // industrialio-buffer.c:283-284: no event, ever
}

// The config's IMU reads through the unbindable calls, bound for now.
DaemonConfig unbindable(DaemonConfig cfg) {
  cfg.imu.iio.syscalls.read = unbindable_read;
  cfg.imu.iio.syscalls.poll = unbindable_poll;
  g_unbound = false;
  return cfg;
}

// What an unbind removes: iio_device_unregister deletes the node and the
// sysfs directory (industrialio-core.c:2115), and the trigger goes with the
// driver (devm_iio_trigger_register, imu/adis_trigger.c:103).
void unregister(const TempTree& t, const FakeIioDevice& dev) {
  for (const std::string& gone : {dev.dir, dev.node, std::string("sys/bus/iio/devices/trigger0")})
    std::filesystem::remove_all(t.root() / gone);
}

}  // namespace

TEST(IioBackend, TheOldDefaultNameFailsTheStartAndTheNewDefaultFindsTheVariant) {
  TempTree t;
  const FakeIioDevice dev = make_adis(t, kAdis16475_2);
  const std::string e = start_error(iio_config(t, "device = \"adis16475\"\n"));
  EXPECT_NE(e.find("no IIO device named 'adis16475' (found: adis16475-2)"), std::string::npos) << e;
  EXPECT_NE(e.find("use 'adis16475-2' or 'adis16475*'"), std::string::npos) << e;
  EXPECT_EQ(dev.get("buffer/enable"), "0");
  EXPECT_EQ(start_error(iio_config(t, "")), "started");  // imu.iio.device defaults to "adis1647*"
  EXPECT_EQ(dev.get("trigger/current_trigger"), "adis16475-2-dev0");
}

TEST(IioBackend, AnUnboundDeviceIsReportedAtTheFirstTimeoutAndSetUpAgainWhenItReturns) {
  TempTree t;
  const DaemonConfig cfg = unbindable(iio_config(t, "device = \"adis16475-2\"\n"));
  const FakeIioDevice first = make_adis(t, kAdis16475_2);
  IioImuSource src(cfg.imu);
  const std::int32_t g[3] = {1, 2, 3}, a[3] = {4, 5, 6};
  ImuSample s;
  {
    FifoWriter w(t.root() / first.node);
    w.put(adis_record(g, a, 0, 77));
    ASSERT_EQ(src.wait_sample(s), ImuSource::Result::kSample);
  }
  EXPECT_EQ(s.t_ns, 77);
  EXPECT_FALSE(src.health().vanished);

  // The unbind: the first wait sees it, one poll timeout after the last record.
  g_unbound = true;
  EXPECT_EQ(src.wait_sample(s), ImuSource::Result::kNone);
  EXPECT_TRUE(src.health().vanished);
  EXPECT_EQ(src.read_failures(), 1u);
  // The old id stays taken while a reader holds the node (iio_chrdev_open
  // takes a reference, industrialio-core.c:1772; the id is freed at release,
  // :1637), so the driver comes back as iio:device1.
  unregister(t, first);
  src.maintain();  // closes the vanished device; the first attempt waits kReopenInterval
  EXPECT_EQ(src.wait_sample(s), ImuSource::Result::kNone);
  EXPECT_TRUE(src.health().vanished);
  g_unbound = false;
  const FakeIioDevice second = make_adis(t, kAdis16475_2, 1, 1);
  std::this_thread::sleep_for(IioImuSource::kReopenInterval + std::chrono::milliseconds(50));
  src.maintain();
  EXPECT_EQ(second.get("buffer/enable"), "1");
  EXPECT_EQ(second.get("trigger/current_trigger"), "adis16475-2-dev1");
  FifoWriter w(t.root() / second.node);
  ASSERT_GE(w.fd, 0);
  w.put(adis_record(g, a, 0, 99));
  ImuSource::Result r = ImuSource::Result::kNone;
  for (int calls = 0; calls < 100 && r != ImuSource::Result::kSample; ++calls) r = src.wait_sample(s);
  ASSERT_EQ(r, ImuSource::Result::kSample);
  EXPECT_EQ(s.t_ns, 99);
  EXPECT_FALSE(src.health().vanished);
  EXPECT_EQ(src.health().reconnects, 1u);
  EXPECT_EQ(src.read_failures(), 1u);
}

TEST(IioBackend, ASetupThatFailsWhileTheDeviceIsBackHalfWayIsTriedAgain) {
  // udev may create the node after the sysfs directory appears: the first
  // attempt fails (no node), the next one, an interval later, succeeds.
  TempTree t;
  const DaemonConfig cfg = unbindable(iio_config(t, "device = \"adis16475-2\"\n"));
  const FakeIioDevice first = make_adis(t, kAdis16475_2);
  IioImuSource src(cfg.imu);
  ImuSample s;
  g_unbound = true;
  EXPECT_EQ(src.wait_sample(s), ImuSource::Result::kNone);
  ASSERT_TRUE(src.health().vanished);
  src.maintain();
  g_unbound = false;
  std::filesystem::remove(t.root() / first.node);
  std::this_thread::sleep_for(IioImuSource::kReopenInterval + std::chrono::milliseconds(50));
  src.maintain();  // fails: no node
  EXPECT_EQ(src.wait_sample(s), ImuSource::Result::kNone);
  EXPECT_TRUE(src.health().vanished);
  ASSERT_EQ(::mkfifo((t.root() / first.node).c_str(), 0600), 0);
  std::this_thread::sleep_for(IioImuSource::kReopenInterval + std::chrono::milliseconds(50));
  src.maintain();
  const FifoWriter w(t.root() / first.node);  // a FIFO without a writer reads as EOF, i.e. vanished
  ASSERT_GE(w.fd, 0);
  EXPECT_EQ(src.wait_sample(s), ImuSource::Result::kNone);  // taken over; nothing written yet
  EXPECT_FALSE(src.health().vanished);
  EXPECT_EQ(src.health().reconnects, 1u);
}

namespace {

// Writes one ADIS16475-2 record per 5 ms stamped now (CLOCK_MONOTONIC, as the
// timestamp channel is by default), level and at rest, to whichever node
// `node` names; "" = none (unbound). The daemon must have opened the node
// first (a FIFO refuses a writer without a reader), so it retries the open.
class Feeder {
 public:
  explicit Feeder(const std::filesystem::path& root) : root_(root), thread_([this] { run(); }) {}
  ~Feeder() {
    stop_ = true;
    thread_.join();
  }
  void feed(const std::string& node) {
    const std::lock_guard<std::mutex> lock(mutex_);
    node_ = node;
  }

 private:
  void run() {
    std::string open_node;
    std::unique_ptr<FifoWriter> w;
    const std::int32_t g[3] = {0, 0, 0}, a[3] = {0, 0, -262'144'000};  // -1 g on z (4000 LSB/g << 16)
    while (!stop_) {
      std::string want;
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        want = node_;
      }
      if (want != open_node) {
        w.reset();
        open_node.clear();
      }
      if (!want.empty() && !w) {
        auto try_w = std::make_unique<FifoWriter>(root_ / want);
        if (try_w->fd >= 0) {
          w = std::move(try_w);
          open_node = want;
        }
      }
      if (w) w->put(adis_record(g, a, 250, monotonic_ns()));
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  std::filesystem::path root_;
  std::mutex mutex_;
  std::string node_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

TEST(IioBackend, TheDaemonDegradesWhenItsImuIsUnboundAndRecoversWhenItIsBoundAgain) {
  TempTree t;
  const FakeIioDevice first = make_adis(t, kAdis16475_2);
  std::string config = short_daemon_config(
      (t.root() / "state").string(),
      "[imu.iio]\ndevice = \"adis16475-2\"\nsysfs_root = \"" + (t.root() / "sys").string() + "\"\ndev_root = \"" +
          (t.root() / "dev").string() + "\"\nsampling_frequency_hz = 200.0\npoll_timeout_ms = 20\n");
  config.insert(config.find("[imu]\n") + 6, "backend = \"iio\"\nrate_hz = 200.0\n");
  // No simulated IMU: its error keys are refused, so the [sim] section goes.
  const std::size_t sim = config.find("[sim]\n");
  config.erase(sim, config.find("[imu.iio]") - sim);
  const DaemonConfig cfg = unbindable(parse_config(config, "iio-daemon-test.toml"));
  Daemon d(cfg);
  ASSERT_EQ(d.start(), "");
  {
    Feeder feeder(t.root());
    feeder.feed(first.node);
    const auto bound = std::chrono::seconds(20);  // bounds each wait; a loaded machine is slow, not wrong
    DaemonStatus st = wait_for(
        d, [](const DaemonStatus& s) { return s.counters.imu_samples > 400; }, bound);
    ASSERT_GT(st.counters.imu_samples, 400u);
    EXPECT_FALSE(st.flags.imu_vanished);
    EXPECT_FALSE(st.flags.imu_stale);

    g_unbound = true;
    feeder.feed("");
    const auto unbound_at = std::chrono::steady_clock::now();
    unregister(t, first);
    st = wait_for(
        d, [](const DaemonStatus& s) { return s.flags.imu_vanished; }, bound);
    const double seen_after_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - unbound_at).count();
    ASSERT_TRUE(st.flags.imu_vanished);
    std::printf("vanish in the status after %.0f ms (poll timeout 20 ms, housekeeping period 50 ms)\n", seen_after_ms);
    st = wait_for(
        d, [](const DaemonStatus& s) { return s.state == DaemonState::kDegradedImuStale; }, bound);
    EXPECT_EQ(st.state, DaemonState::kDegradedImuStale);
    EXPECT_TRUE(st.flags.imu_stale);
    const std::uint64_t samples_while_gone = st.counters.imu_samples;

    // Bound again, as the next device (the old id is released only now).
    g_unbound = false;
    const FakeIioDevice second = make_adis(t, kAdis16475_2, 1, 1);
    feeder.feed(second.node);
    st = wait_for(
        d,
        [&](const DaemonStatus& s) {
          return s.counters.imu_reconnects == 1 && !s.flags.imu_vanished && !s.flags.imu_stale &&
                 s.state != DaemonState::kDegradedImuStale && s.counters.imu_samples > samples_while_gone + 200;
        },
        bound);
    EXPECT_EQ(st.counters.imu_reconnects, 1u);
    EXPECT_FALSE(st.flags.imu_vanished);
    EXPECT_FALSE(st.flags.imu_stale);
    EXPECT_GT(st.counters.imu_samples, samples_while_gone + 200);
    EXPECT_EQ(second.get("buffer/enable"), "1");
    EXPECT_EQ(second.get("trigger/current_trigger"), "adis16475-2-dev1");
    // Stopped while fed: a FIFO whose writer closes reads as a vanish.
    d.request_stop("test");
    EXPECT_EQ(d.join(), 0);
  }
  const std::vector<Transition> ts = d.transitions();
  EXPECT_TRUE(saw(ts, DaemonState::kAligning, DaemonState::kDegradedImuStale) ||
              saw(ts, DaemonState::kNavigating, DaemonState::kDegradedImuStale));
  EXPECT_TRUE(saw(ts, DaemonState::kDegradedImuStale, DaemonState::kAligning) ||
              saw(ts, DaemonState::kDegradedImuStale, DaemonState::kNavigating));
}
