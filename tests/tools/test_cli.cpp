// The rotahrs tool as a user runs it: exit codes, messages, files.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>

#include <boost/interprocess/mapped_region.hpp>
#include <boost/interprocess/shared_memory_object.hpp>

#include <nlohmann/json.hpp>

#include "core/frames.hpp"
#include "ipc/snapshot.hpp"
#include "storage/atomic_file.hpp"
#include "storage/calibration_file.hpp"
#include "tests/support/isolation.hpp"
#include "tests/support/scratch_dir.hpp"

namespace fs = std::filesystem;

namespace {

struct CliRun {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

// `prefix` goes before the program (another user, say); `timeout_s` > 0
// kills a run that would hang (exit code 124).
CliRun run(const std::string& args, int timeout_s = 0, const std::string& prefix = "") {
  const std::string bound = timeout_s > 0 ? "timeout -s KILL " + std::to_string(timeout_s) + " " : "";
  const std::string cmd = bound + prefix + std::string(ROTAHRS_CLI) + " " + args + " 2>&1";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 512> buf{};
  while (fgets(buf.data(), static_cast<int>(buf.size()), p)) r.out += buf.data();
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// As root every segment is readable: run as nobody so that permissions apply.
std::string as_other_user() {
  return geteuid() == 0 ? "/usr/bin/setpriv --reuid=65534 --regid=65534 --clear-groups " : "";
}

std::string temp_dir(const char* tag) { return rotahrs::testing::scratch_dir(std::string("cli-") + tag).string(); }

}  // namespace

TEST(Cli, BadInputExitsTwoNamingTheKey) {
  CliRun r = run("sim paper-constant --set gyro.bais_deg_h=1 --no-plot");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("gyro.bais_deg_h"), std::string::npos) << r.out;
  r = run("sim paper-constant --set run.duration_s=-3 --no-plot");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("run.duration_s"), std::string::npos) << r.out;
  r = run("sim no-such-scenario");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("unknown scenario"), std::string::npos) << r.out;
  r = run("sim paper-constant --runs -4");
  EXPECT_EQ(r.exit_code, 2);
  r = run("frobnicate");
  EXPECT_EQ(r.exit_code, 2);
}

TEST(Cli, SimWritesTableJsonAndCsv) {
  const std::string out = temp_dir("sim");
  const CliRun r = run("sim paper-sources-bias --no-plot -q --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("heading"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(fs::path(out) / "paper-sources-bias" / "paper-sources-bias.csv"));
  const CliRun j = run("sim paper-sources-bias --no-plot -q --json --out " + out);
  ASSERT_EQ(j.exit_code, 0) << j.out;
  const auto doc = nlohmann::json::parse(j.out);
  EXPECT_EQ(doc["scenario"], "paper-sources-bias");
  EXPECT_TRUE(doc["modes"].contains("rotating"));
  fs::remove_all(out);
}

TEST(Cli, CalibrateWritesALoadableFile) {
  const std::string out = temp_dir("cal");
  const std::string file = out + "/cal.toml";
  const CliRun r = run("calibrate --out " + file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const rotahrs::storage::CalibrationRecord rec = rotahrs::storage::load_calibration(file);
  // paper-install mounts the IMU 1 deg off on each axis.
  EXPECT_NEAR(rec.result.euler.pitch_rad * rotahrs::kRadToDeg, 1.0, 0.05);
  EXPECT_NEAR(rec.result.euler.roll_rad * rotahrs::kRadToDeg, 1.0, 0.05);
  EXPECT_NEAR(rec.result.euler.yaw_rad * rotahrs::kRadToDeg, 1.0, 0.05);
  fs::remove_all(out);
}

TEST(Cli, GetReportsNoWriterThenReadsTheSnapshot) {
  const rotahrs::test::ShmSegment segment("rotahrs-cli-test-" +
                                          std::to_string(::getpid()));  // removed on every way out
  const std::string& name = segment.name();
  CliRun r = run("get --name " + name);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("not running"), std::string::npos) << r.out;

  rotahrs::ipc::WriterOptions wo;
  wo.name = name;
  {
    rotahrs::ipc::SnapshotWriter writer(wo);
    rotahrs::ipc::Snapshot s{};
    s.pitch_rad = 1.5 * rotahrs::kDegToRad;
    s.heading_rad = 123.25 * rotahrs::kDegToRad;
    s.output_count = 7;
    writer.publish(s);
    r = run("get --json --name " + name);
    ASSERT_EQ(r.exit_code, 0) << r.out;
    const auto doc = nlohmann::json::parse(r.out);
    EXPECT_NEAR(doc["pitch_deg"].get<double>(), 1.5, 1e-12);
    EXPECT_NEAR(doc["heading_deg"].get<double>(), 123.25, 1e-12);
    EXPECT_EQ(doc["counters"]["outputs"], 7);
  }
  // Writer gone: the lock is released, so "not running" again.
  r = run("get --name " + name);
  EXPECT_EQ(r.exit_code, 3) << r.out;
}

TEST(Cli, GetAndWatchNameTheLayoutVersionTheyFound) {
  namespace bip = boost::interprocess;
  const rotahrs::test::ShmSegment segment("rotahrs-cli-v3-" + std::to_string(::getpid()));  // removed on every way out
  const std::string& name = segment.name();
  {
    // The header a version-3 rotahrsd wrote (docs/snapshot-layout.md history):
    // one word short of version 4, and version 2 had the same sizes.
    bip::shared_memory_object shm(bip::create_only, name.c_str(), bip::read_write, bip::permissions(0600));
    shm.truncate(440);
    bip::mapped_region region(shm, bip::read_write);
    auto* w = static_cast<std::uint64_t*>(region.get_address());
    w[0] = ROTAHRS_SHM_MAGIC;
    w[1] = 3;
    w[2] = 440;
    w[3] = 312;
  }
  for (const char* cmd : {"get", "watch --seconds 1"}) {
    const CliRun r = run(std::string(cmd) + " --name " + name);
    EXPECT_EQ(r.exit_code, 5) << cmd << ": " << r.out;
    EXPECT_NE(r.out.find("layout version 3; this rotahrs reads version 4"), std::string::npos) << r.out;
  }
}

TEST(Cli, GetSaysWhenTheHeadingIsUnknown) {
  const rotahrs::test::ShmSegment segment("rotahrs-cli-heading-" +
                                          std::to_string(::getpid()));  // removed on every way out
  const std::string& name = segment.name();
  rotahrs::ipc::WriterOptions wo;
  wo.name = name;
  {
    rotahrs::ipc::SnapshotWriter writer(wo);
    rotahrs::ipc::Snapshot s{};
    s.status_flags = ROTAHRS_FLAG_ALIGNED | ROTAHRS_FLAG_HEADING_UNKNOWN | ROTAHRS_FLAG_GYRO_CAL;
    s.sigma_heading_rad = M_PI;
    s.w_nd_d_rad_s[2] = 0.5 * rotahrs::kDegToRad;
    writer.publish(s);
    CliRun r = run("get --name " + name);
    EXPECT_EQ(r.exit_code, 0) << r.out;
    EXPECT_NE(r.out.find("heading unknown"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("flags aligned,heading-unknown,gyro-cal"), std::string::npos) << r.out;
    r = run("get --json --name " + name);
    ASSERT_EQ(r.exit_code, 0) << r.out;
    const auto doc = nlohmann::json::parse(r.out);
    EXPECT_EQ(doc["heading_known"], false);
    EXPECT_NEAR(doc["sigma_deg"][2].get<double>(), 180.0, 1e-9);
    EXPECT_NEAR(doc["w_nd_d_deg_s"][2].get<double>(), 0.5, 1e-12);

    s.status_flags = ROTAHRS_FLAG_ALIGNED;
    writer.publish(s);
    r = run("get --name " + name);
    EXPECT_EQ(r.out.find("heading unknown"), std::string::npos) << r.out;
  }
}

TEST(Cli, WatchShowsTheSchemeStepPhaseAndTheRateOfEachTopic) {
  const rotahrs::test::ShmSegment segment("rotahrs-cli-watch-" +
                                          std::to_string(::getpid()));  // removed on every way out
  const std::string& name = segment.name();
  rotahrs::ipc::WriterOptions wo;
  wo.name = name;
  rotahrs::ipc::SnapshotWriter writer(wo);
  // A writer at 100 Hz whose counters grow at known rates: attitude and ROS
  // Imu 20 Hz, status 2 Hz, no raw IMU; step 5 of 16 at 40 %.
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::uint64_t i = 0; !stop.load(); ++i) {
      std::this_thread::sleep_until(t0 + std::chrono::milliseconds(10 * i));
      rotahrs::ipc::Snapshot s{};
      s.t_ns = static_cast<std::int64_t>(i) * 10'000'000;
      s.output_count = i;
      s.imu_samples = i;
      s.state = ROTAHRS_STATE_RUNNING;
      s.table_activity = ROTAHRS_TABLE_SCHEME;
      s.scheme_step = 4;
      s.scheme_steps = 16;
      s.scheme_cycles = 2;
      s.step_phase = 0.4;
      s.dds_attitude_samples = s.dds_ros_imu_samples = i / 5;
      s.dds_status_samples = i / 50;
      writer.publish(s);
    }
  });
  const CliRun r = run("watch --seconds 2.5 --rate 2 --name " + name);
  stop.store(true);
  publisher.join();
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("table scheme step 5/16, turning 40 %, cycle 3"), std::string::npos) << r.out;
  // The last frame's rates (the first frame is still measuring).
  const std::regex rates(
      R"(rates /s: snapshot ([0-9.]+), imu ([0-9.]+), dds attitude ([0-9.]+), ros imu ([0-9.]+), status ([0-9.]+), imu_raw ([0-9.]+))");
  std::smatch m, last;
  for (auto it = r.out.cbegin(); std::regex_search(it, r.out.cend(), m, rates); it = m.suffix().first) last = m;
  ASSERT_FALSE(last.empty()) << r.out;
  EXPECT_NEAR(std::stod(last[1]), 100.0, 15.0) << r.out;
  EXPECT_NEAR(std::stod(last[2]), 100.0, 15.0);
  EXPECT_NEAR(std::stod(last[3]), 20.0, 4.0);
  EXPECT_NEAR(std::stod(last[4]), 20.0, 4.0);
  EXPECT_NEAR(std::stod(last[5]), 2.0, 2.1);  // 1 or 2 status samples per half-second frame
  EXPECT_EQ(std::stod(last[6]), 0.0);
}

// ---------------------------------------------------------------- faults (issue 12)

TEST(CliFaults, GetOnAFifoSaysWhatItIsInsteadOfHanging) {
  const rotahrs::test::ShmSegment segment("rotahrs-cli-fifo-" +
                                          std::to_string(::getpid()));  // removed on every way out
  const std::string& name = segment.name();
  const std::string path = "/dev/shm/" + name;
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  for (const char* cmd : {"get", "watch --seconds 1"}) {
    const CliRun r = run(std::string(cmd) + " --name " + name, 20);
    EXPECT_EQ(r.exit_code, 5) << cmd << ": " << r.out;
    EXPECT_NE(r.out.find(path + " is a FIFO, not a regular file"), std::string::npos) << r.out;
  }
}

TEST(CliFaults, GetWithoutPermissionSaysPermissionDenied) {
  const rotahrs::test::ShmSegment segment("rotahrs-cli-eacces-" +
                                          std::to_string(::getpid()));  // removed on every way out
  const std::string& name = segment.name();
  rotahrs::ipc::WriterOptions wo;
  wo.name = name;
  wo.mode = 0000;
  {
    rotahrs::ipc::SnapshotWriter writer(wo);
    writer.publish(rotahrs::ipc::Snapshot{});
    for (const char* cmd : {"get", "get --json", "watch --seconds 1"}) {
      const CliRun r = run(std::string(cmd) + " --name " + name, 20, as_other_user());
      EXPECT_EQ(r.exit_code, 7) << cmd << ": " << r.out;
      EXPECT_NE(r.out.find("permission denied: /dev/shm/" + name), std::string::npos) << r.out;
      EXPECT_EQ(r.out.find("not running"), std::string::npos) << r.out;
    }
  }
}

TEST(CliFaults, SetHeadingRefusesAnArgumentThatIsNoFiniteNumber) {
  for (const std::string arg : {"", "abc", "nan", "inf", "1e400", "90deg", " 90"}) {
    const CliRun r = run("cmd set-heading '" + arg + "' --timeout 0.5", 30);
    EXPECT_EQ(r.exit_code, 2) << "'" << arg << "': " << r.out;
    EXPECT_NE(r.out.find("set-heading: '" + arg + "' is not"), std::string::npos) << r.out;
  }
  const CliRun r = run("cmd park 3 --timeout 0.5", 30);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("park takes no argument (got '3')"), std::string::npos) << r.out;
}

TEST(CliFaults, ABadCalibrationFileExitsTwoNamingFileAndKey) {
  const std::string dir = temp_dir("calcheck");
  const std::string good = dir + "/good.toml";
  CliRun r = run("calibrate --out " + good, 300);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  r = run("calibrate --check " + good, 30);
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("C_b_r"), std::string::npos) << r.out;

  std::string text = rotahrs::storage::read_file(good);
  text.replace(text.find("version = 1"), 11, "version = 1.5");
  const std::string bad = dir + "/bad.toml";
  rotahrs::storage::write_file_atomically(bad, text);
  r = run("calibrate --check " + bad, 30);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(bad + ": 'version' 1.5 is not an integer"), std::string::npos) << r.out;
  r = run("calibrate --check " + dir + "/missing.toml", 30);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(dir + "/missing.toml"), std::string::npos) << r.out;
  fs::remove_all(dir);
}
