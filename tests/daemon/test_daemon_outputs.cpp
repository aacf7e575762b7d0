// rotahrsd's outputs and commands end to end: the real binary as a child
// process (simulated rig, short config, bounded run), read from this process
// through shared memory (ipc::SnapshotReader), DDS on loopback (ctest sets
// CYCLONEDDS_URI), the `rotahrs` CLI, the ROS 2 diagnostics read by a
// participant of this process, and the NMEA stream decoded by gpsd on
// loopback (skipped where gpsd is absent). Truth is the simulator's
// configuration and the values sent, never the daemon's own output. Each test
// has its own segment name (removed at its end) and a DDS domain claimed for
// it (tests/support/isolation.hpp: parallel tests, parallel runs and a live
// rotahrsd on this machine never share one); only PIDs started here are signalled.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "ipc/dds.hpp"
#include "ipc/snapshot.hpp"
#include "storage/calibration_file.hpp"
#include "tests/daemon/daemon_test_config.hpp"
#include "tests/daemon/loopback_port.hpp"
#include "tests/ipc/child_process.hpp"
#include "tests/support/isolation.hpp"
#include "tests/support/scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using rotahrs::ipc::test::ChildProcess;
namespace ipc = rotahrs::ipc;

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr double kTruthHeadingDeg = 30.0;        // [sim] heading_deg default; pitch 2, roll -1
constexpr double kOutputPeriodNs = 1e9 / 200.0;  // one record per IMU sample at imu.rate_hz 200

struct RunningDaemon {
  fs::path dir;
  rotahrs::test::ShmSegment shm_name;  // the daemon's segment, removed when the test ends
  rotahrs::test::DdsDomain domain;     // this test's own while the daemon runs
  std::unique_ptr<ChildProcess> child;

  // sim_extra: more [sim] keys; sections: whole extra sections; estimator,
  // step_s: as short_daemon_config's.
  explicit RunningDaemon(const char* name, const std::string& sim_extra = "", const std::string& sections = "",
                         const std::string& outputs_extra = "",
                         const std::string& estimator = "level_mode = \"static\"\nstatic_level_s = 1.0\n",
                         const std::string& step_s = "2.0")
      : dir(rotahrs::testing::scratch_dir(std::string("rotahrsd-out-") + name)),
        shm_name(std::string("rotahrs-test-") + name + "-" + std::to_string(::getpid())) {
    const std::string outputs = "shm_name = \"" + shm_name.name() + "\"\ndds_domain = " + domain.str() +
                                "\nattitude_rate_hz = 20.0\nstatus_rate_hz = 2.0\n" + outputs_extra;
    std::ofstream(dir / "rotahrsd.toml") << short_daemon_config((dir / "state").string(), sim_extra + sections, outputs,
                                                                estimator, step_s);
    // A bounded run: the daemon stops by itself even if this test dies.
    child = std::make_unique<ChildProcess>(
        std::vector<std::string>{ROTAHRSD_PATH, "--config", (dir / "rotahrsd.toml").string(), "--run-for", "90"});
  }
  ~RunningDaemon() { stop(); }
  ipc::DdsSettings dds() const {
    return {
        .domain_id = static_cast<dds_domainid_t>(domain.id()), .ros_imu_topic = "/rotahrs/imu", .imu_frame_id = "x"};
  }
  void stop() {
    if (!child || child->pid() <= 0) return;
    kill(child->pid(), SIGTERM);  // our child's own PID
    child->wait_exit();
    child.reset();
  }
};

// Reads until `pred` holds (or the bound passes); the last snapshot read in `out`.
bool wait_snapshot(ipc::SnapshotReader& reader, ipc::Snapshot& out,
                   const std::function<bool(const ipc::Snapshot&)>& pred, std::chrono::seconds bound) {
  const auto until = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < until) {
    ipc::Snapshot s{};
    if (reader.read(s) == ipc::ReadResult::kOk) {
      out = s;
      if (pred(s)) return true;
    }
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

bool is_running(const ipc::Snapshot& s) { return s.state == ROTAHRS_STATE_RUNNING; }

double wrap_deg(double d) { return std::remainder(d, 360.0); }

}  // namespace

TEST(DaemonOutputs, DdsAttitudeMatchesTheSnapshotAndImuHasTheRos2NameAndType) {
  RunningDaemon d("dds");
  ipc::SnapshotReader reader({.name = d.shm_name});
  ipc::Snapshot snap{};
  ASSERT_TRUE(wait_snapshot(reader, snap, is_running, 30s)) << "state " << snap.state;  // levelled, navigating

  ipc::DdsNode node(d.dds());
  ipc::DdsSubscriber attitude(node, ipc::Topic::kAttitude);
  ipc::DdsSubscriber imu(node, ipc::Topic::kRosImu);
  ipc::DdsSubscriber status(node, ipc::Topic::kStatus);

  // Snapshots by record time, read faster than they are written, while DDS samples come in.
  std::map<std::int64_t, ipc::Snapshot> by_time;
  std::vector<rotahrs_dds_Attitude> dds;
  std::vector<rotahrs_dds_Status> statuses;
  std::vector<ipc::RosImu> ros;
  const auto until = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < until) {
    if (reader.read(snap) == ipc::ReadResult::kOk) by_time[snap.t_ns] = snap;
    for (const auto& a : attitude.take<rotahrs_dds_Attitude>()) dds.push_back(a);
    for (const auto& st : status.take<rotahrs_dds_Status>()) statuses.push_back(st);
    for (auto& m : imu.take_ros_imu()) ros.push_back(std::move(m));
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_GE(dds.size(), 20u) << "20 Hz for 3 s";
  ASSERT_FALSE(ros.empty());
  ASSERT_FALSE(statuses.empty()) << "rotahrs/status at 1 Hz, the latest kept for late readers";

  // The simulated rig says so in every output (issue 14): snapshot, Attitude, Status.
  for (const auto& [t_ns, s] : by_time) EXPECT_EQ(s.source, std::uint64_t{ROTAHRS_SOURCE_SIM}) << t_ns;
  for (const auto& a : dds) EXPECT_EQ(a.source, rotahrs_dds_SOURCE_SIM) << a.t_ns;
  for (const auto& st : statuses) EXPECT_EQ(st.source, rotahrs_dds_SOURCE_SIM) << st.t_ns;

  std::size_t matched = 0;
  double worst_deg = 0.0;
  for (const auto& a : dds) {
    // The vehicle is static in the simulator: the heading is the configured one.
    EXPECT_NEAR(wrap_deg(a.heading_rad * kRadToDeg - kTruthHeadingDeg), 0.0, 0.5);
    EXPECT_EQ(a.state, rotahrs_dds_STATE_RUNNING);
    auto it = by_time.lower_bound(a.t_ns - static_cast<std::int64_t>(kOutputPeriodNs));
    if (it == by_time.end() || std::abs(static_cast<double>(it->first - a.t_ns)) > kOutputPeriodNs) continue;
    ++matched;
    const ipc::Snapshot& s = it->second;
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(a.q_d_n[i], s.q_d_n[i], 1e-4);
    worst_deg =
        std::max({worst_deg, std::abs(wrap_deg((a.heading_rad - s.heading_rad) * kRadToDeg)),
                  std::abs((a.pitch_rad - s.pitch_rad) * kRadToDeg), std::abs((a.roll_rad - s.roll_rad) * kRadToDeg)});
  }
  EXPECT_GE(matched, dds.size() / 2) << "most DDS samples have a snapshot within one output period";
  EXPECT_LT(worst_deg, 0.01);
  std::printf("DDS vs snapshot: %zu of %zu attitude samples matched within one output period, worst %.2e deg\n",
              matched, dds.size(), worst_deg);

  // The ROS 2 names on the wire: topic "rt/rotahrs/imu", type sensor_msgs::msg::dds_::Imu_.
  char name[128] = {}, type[128] = {};
  const dds_entity_t topic = dds_get_topic(imu.reader());
  ASSERT_EQ(dds_get_name(topic, name, sizeof name), static_cast<dds_return_t>(std::strlen("rt/rotahrs/imu")));
  EXPECT_STREQ(name, "rt/rotahrs/imu");
  ASSERT_GT(dds_get_type_name(topic, type, sizeof type), 0);
  EXPECT_STREQ(type, "sensor_msgs::msg::dds_::Imu_");
  EXPECT_EQ(ros.front().frame_id, "rotahrs_base");  // outputs.imu_frame_id default
  d.stop();
}

// The table angles (az, ay) in deg that docs/design.md sec. 5.2-5.3 gives for step
// `step` (0-based) of the 16-step scheme at phase u: the table of
// angles after each step and its profile angle(u) = pi u - 0.5 sin(2 pi u).
std::pair<double, double> brief_scheme_angles_deg(std::uint64_t step, double u) {
  constexpr double kAfter[8][2] = {{180, 0}, {180, 180}, {0, 180}, {0, 0}, {0, 180}, {180, 180}, {180, 0}, {0, 0}};
  // Steps 9-16 reverse every sense of 1-8: the same angles negated.
  const auto after = [&](std::uint64_t i) {
    const double sign = i < 8 ? 1.0 : -1.0;
    return std::pair<double, double>{sign * kAfter[i % 8][0], sign * kAfter[i % 8][1]};
  };
  const auto [az0, ay0] = step == 0 ? std::pair<double, double>{0, 0} : after(step - 1);
  const auto [az1, ay1] = after(step);
  const double fraction = u - std::sin(2.0 * 3.14159265358979323846 * u) / (2.0 * 3.14159265358979323846);
  return {az0 + fraction * (az1 - az0), ay0 + fraction * (ay1 - ay0)};
}

TEST(DaemonOutputs, SnapshotCarriesTheSchemeStepPhaseAndTheRateOfEachTopic) {
  RunningDaemon d("activity", "", "", "imu_raw_rate_hz = 10.0\n");
  ipc::SnapshotReader reader({.name = d.shm_name});
  ipc::Snapshot snap{};
  ASSERT_TRUE(wait_snapshot(
      reader, snap, [](const ipc::Snapshot& s) { return is_running(s) && s.table_activity == ROTAHRS_TABLE_SCHEME; },
      30s));

  ipc::DdsNode node(d.dds());
  ipc::DdsSubscriber attitude(node, ipc::Topic::kAttitude);
  ASSERT_TRUE(attitude.wait(DDS_SECS(10)));
  attitude.take<rotahrs_dds_Attitude>();  // count from here

  // Step and phase against the scheme of docs/design.md sec. 5.2, for every snapshot over 5 s (2 s steps: 2.5 steps).
  ipc::Snapshot first{}, last{};
  ASSERT_EQ(reader.read(first), ipc::ReadResult::kOk);
  std::size_t received = 0, compared = 0;
  double worst_deg = 0.0;
  std::set<std::uint64_t> steps_seen;
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < until) {
    received += attitude.take<rotahrs_dds_Attitude>().size();
    if (reader.read(snap) != ipc::ReadResult::kOk || snap.table_activity != ROTAHRS_TABLE_SCHEME) continue;
    last = snap;
    EXPECT_EQ(snap.scheme_steps, 16U);
    ASSERT_LT(snap.scheme_step, 16U);
    EXPECT_GE(snap.step_phase, 0.0);
    EXPECT_LE(snap.step_phase, 1.0);
    steps_seen.insert(snap.scheme_step);
    const auto [az, ay] = brief_scheme_angles_deg(snap.scheme_step, snap.step_phase);
    const double e = std::max(std::abs(wrap_deg(snap.table_az_rad * kRadToDeg - az)),
                              std::abs(wrap_deg(snap.table_ay_rad * kRadToDeg - ay)));
    worst_deg = std::max(worst_deg, e);
    ++compared;
    std::this_thread::sleep_for(3ms);
  }
  received += attitude.take<rotahrs_dds_Attitude>().size();
  ASSERT_GT(compared, 100U);
  EXPECT_GE(steps_seen.size(), 2U) << "the step index advances";
  // The encoder angles are at the record's IMU time, step and phase at the
  // latest motor tick: a few ms apart at up to 180 deg/s (2 s steps).
  EXPECT_LT(worst_deg, 3.0) << "a wrong step or phase is off by tens of degrees";

  // Rates of each topic from the snapshot's counters, over the snapshots' own time span.
  const double span_s = static_cast<double>(last.t_ns - first.t_ns) * 1e-9;
  ASSERT_GT(span_s, 4.0);
  const auto rate = [&](std::uint64_t a, std::uint64_t b) { return static_cast<double>(b - a) / span_s; };
  const double attitude_hz = rate(first.dds_attitude_samples, last.dds_attitude_samples);
  const double ros_hz = rate(first.dds_ros_imu_samples, last.dds_ros_imu_samples);
  const double status_hz = rate(first.dds_status_samples, last.dds_status_samples);
  const double raw_hz = rate(first.dds_imu_raw_samples, last.dds_imu_raw_samples);
  const double imu_hz = rate(first.imu_samples, last.imu_samples);
  std::printf(
      "topic rates from the snapshot: attitude %.2f, ros imu %.2f, status %.2f, imu_raw %.2f, imu %.1f Hz; "
      "%zu attitude samples received here vs %llu counted; step/phase vs the brief's scheme: worst %.2f deg over %zu "
      "snapshots\n",
      attitude_hz, ros_hz, status_hz, raw_hz, imu_hz, received,
      static_cast<unsigned long long>(last.dds_attitude_samples - first.dds_attitude_samples), worst_deg, compared);
  EXPECT_NEAR(attitude_hz, 20.0, 2.0) << "outputs.attitude_rate_hz";
  EXPECT_NEAR(ros_hz, 20.0, 2.0);
  EXPECT_NEAR(status_hz, 2.0, 0.5) << "outputs.status_rate_hz (no state change here)";
  EXPECT_NEAR(raw_hz, 10.0, 1.5) << "outputs.imu_raw_rate_hz";
  EXPECT_NEAR(imu_hz, 200.0, 20.0) << "imu.rate_hz";
  // What the counters say was written is what a subscriber received (reliable,
  // on loopback); this reader keeps only the newest sample (KEEP_LAST 1), so a
  // stall of this test loop longer than 50 ms could lose one: 5 % slack.
  const double counted = static_cast<double>(last.dds_attitude_samples - first.dds_attitude_samples);
  EXPECT_NEAR(static_cast<double>(received), counted, std::max(3.0, 0.05 * counted));
  d.stop();
}

TEST(DaemonOutputs, InvalidCommandsAreRejectedWithAReasonValidOnesApplied) {
  RunningDaemon d("cmd");
  ipc::SnapshotReader reader({.name = d.shm_name});
  ipc::Snapshot snap{};
  ASSERT_TRUE(wait_snapshot(reader, snap, is_running, 30s)) << "state " << snap.state;  // levelled, navigating

  ipc::DdsNode node(d.dds());
  ipc::DdsCommandClient client(node, "test-daemon-outputs");
  const auto ask = [&](ipc::CommandKind kind, double heading) {
    const std::uint64_t id = client.send(kind, heading, DDS_SECS(10));
    return client.wait_reply(id, DDS_SECS(10));
  };

  // Out of range, wrong state, malformed (request id 0, through a raw writer).
  const auto out_of_range = ask(ipc::CommandKind::kSetHeading, 400.0);
  const auto wrong_state = ask(ipc::CommandKind::kResume, 0.0);
  const dds_entity_t raw = dds_create_writer(node.participant(), node.topic(ipc::Topic::kCommand), nullptr, nullptr);
  ASSERT_GT(raw, 0);
  ASSERT_TRUE(ipc::wait_for_readers(raw, 1, DDS_SECS(10)));
  rotahrs_dds_Command bad{};
  std::strcpy(bad.client_id, "test-daemon-outputs");
  bad.kind = rotahrs_dds_CMD_PARK;
  ASSERT_EQ(dds_write(raw, &bad), DDS_RETCODE_OK);
  const auto malformed = client.wait_reply(0, DDS_SECS(10));
  ASSERT_TRUE(out_of_range && wrong_state && malformed);
  EXPECT_FALSE(out_of_range->accepted);
  EXPECT_NE(out_of_range->reason.find("heading_deg"), std::string::npos) << out_of_range->reason;
  EXPECT_FALSE(wrong_state->accepted);
  EXPECT_NE(wrong_state->reason.find("parked"), std::string::npos) << wrong_state->reason;
  EXPECT_FALSE(malformed->accepted);
  EXPECT_NE(malformed->reason.find("malformed"), std::string::npos) << malformed->reason;

  // Still running and producing, the rejections counted.
  const std::uint64_t count_before = snap.output_count;
  ASSERT_TRUE(wait_snapshot(
      reader, snap,
      [&](const ipc::Snapshot& s) {
        return is_running(s) && s.output_count > count_before + 100 && s.commands_rejected == 3;
      },
      10s))
      << "state " << snap.state << " rejected " << snap.commands_rejected;

  // Park: home and hold, outputs go on.
  const auto park = ask(ipc::CommandKind::kPark, 0.0);
  ASSERT_TRUE(park && park->accepted) << (park ? park->reason : "no reply");
  ASSERT_TRUE(wait_snapshot(
      reader, snap, [](const ipc::Snapshot& s) { return s.state == ROTAHRS_STATE_PARKED; }, 10s));
  ASSERT_TRUE(wait_snapshot(
      reader, snap,
      [](const ipc::Snapshot& s) {
        return std::abs(s.table_az_rad) * kRadToDeg < 0.3 && std::abs(s.table_ay_rad) * kRadToDeg < 0.3;
      },
      15s))
      << "table " << snap.table_az_rad * kRadToDeg << " " << snap.table_ay_rad * kRadToDeg;
  std::this_thread::sleep_for(1s);
  const std::uint64_t parked_count = snap.output_count;
  ASSERT_TRUE(wait_snapshot(
      reader, snap, [&](const ipc::Snapshot& s) { return s.output_count > parked_count + 100; }, 10s));
  EXPECT_EQ(snap.state, std::uint64_t{ROTAHRS_STATE_PARKED});
  EXPECT_LT(std::abs(snap.table_az_rad) * kRadToDeg + std::abs(snap.table_ay_rad) * kRadToDeg, 0.3)
      << "it holds at home";

  // Resume: running again, the table turning.
  const auto resume = ask(ipc::CommandKind::kResume, 0.0);
  ASSERT_TRUE(resume && resume->accepted) << (resume ? resume->reason : "no reply");
  ASSERT_TRUE(wait_snapshot(
      reader, snap,
      [](const ipc::Snapshot& s) {
        return is_running(s) && std::abs(s.table_az_rad) * kRadToDeg + std::abs(s.table_ay_rad) * kRadToDeg > 5.0;
      },
      15s));

  // Set-heading: the attitude takes the value sent.
  constexpr double kHeadingSentDeg = 123.4;
  const auto heading = ask(ipc::CommandKind::kSetHeading, kHeadingSentDeg);
  ASSERT_TRUE(heading && heading->accepted) << (heading ? heading->reason : "no reply");
  ASSERT_TRUE(wait_snapshot(
      reader, snap,
      [&](const ipc::Snapshot& s) {
        return (s.status_flags & ROTAHRS_FLAG_HEADING_SET) != 0 &&
               std::abs(wrap_deg(s.heading_rad * kRadToDeg - kHeadingSentDeg)) < 0.05;
      },
      10s))
      << "heading " << snap.heading_rad * kRadToDeg;
  EXPECT_EQ(snap.commands_accepted, 3u);
  EXPECT_EQ(snap.commands_rejected, 3u);
  EXPECT_EQ(snap.state, std::uint64_t{ROTAHRS_STATE_RUNNING});
  d.stop();
}

// Issue 13 end to end: `gyrocompass` over DDS to a daemon navigating with a
// heading 40 deg off (heading_source "config"), as a client would send it.
// The snapshot says how it aligns (GYROCOMPASS), `rotahrs get` names it, the
// north it publishes while aligning is within 3 of its 1-sigma of the
// simulator's truth whenever it is marked known, and navigation resumes
// with the truth within 3 sigma. A low-noise gyro and 0.5 s steps (an 8 s
// cycle, a 40 s budget: five cycles) keep it short. The estimates from 2-4
// cycles take their noise from 3-9 degrees of freedom; with a 1-sigma that
// allowed only for t's variance, one run in about 30 had one beyond 3
// sigma (here: 4.09). The widened 1-sigma leaves about 1 % of runs with one
// of its five estimates beyond 3 sigma, as a normal error would.
TEST(DaemonOutputs, GyrocompassCommandFindsNorthAndSaysHowItAligns) {
  RunningDaemon d("gyrocompass", "gyro_noise_deg_s_rthz = 0.0002\n", "", "",
                  "level_mode = \"cycle\"\nheading_source = \"config\"\nheading_deg = 70.0\n"
                  "gyrocompass_budget_s = 40.0\n",
                  "0.5");
  ipc::SnapshotReader reader({.name = d.shm_name});
  ipc::Snapshot snap{};
  ASSERT_TRUE(wait_snapshot(reader, snap, is_running, 40s)) << "state " << snap.state;
  EXPECT_NEAR(wrap_deg(snap.heading_rad * kRadToDeg - 70.0), 0.0, 0.5) << "the configured, wrong heading";
  EXPECT_EQ(snap.status_flags & ROTAHRS_FLAG_GYROCOMPASS, 0U);

  ipc::DdsNode node(d.dds());
  ipc::DdsCommandClient client(node, "test-gyrocompass");
  const auto reply = client.wait_reply(client.send(ipc::CommandKind::kGyrocompass, 0.0, DDS_SECS(10)), DDS_SECS(10));
  ASSERT_TRUE(reply && reply->accepted) << (reply ? reply->reason : "no reply");
  ASSERT_TRUE(wait_snapshot(
      reader, snap,
      [](const ipc::Snapshot& s) {
        return s.state == ROTAHRS_STATE_ALIGNING && (s.status_flags & ROTAHRS_FLAG_GYROCOMPASS) != 0;
      },
      5s))
      << "state " << snap.state << " flags " << snap.status_flags;
  ChildProcess get({ROTAHRS_CLI, "get", "--json", "--name", d.shm_name});
  std::string text;
  while (auto line = get.read_line(10s)) text += *line + "\n";
  ASSERT_EQ(get.wait_exit(), 0) << text;
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["state"], "aligning");
  EXPECT_NE(j["status_flags"].get<std::string>().find("gyrocompass"), std::string::npos) << text;

  // Aligning: north so far, judged whenever it is marked known.
  long known = 0, beyond = 0;
  double worst_ratio = 0.0;
  ASSERT_TRUE(wait_snapshot(
      reader, snap,
      [&](const ipc::Snapshot& s) {
        if (s.state == ROTAHRS_STATE_ALIGNING && (s.status_flags & ROTAHRS_FLAG_HEADING_UNKNOWN) == 0) {
          ++known;
          const double ratio =
              std::abs(wrap_deg(s.heading_rad * kRadToDeg - kTruthHeadingDeg)) / (s.sigma_heading_rad * kRadToDeg);
          worst_ratio = std::max(worst_ratio, ratio);
          beyond += ratio > 3.0 ? 1 : 0;
        }
        return is_running(s);
      },
      75s))
      << "state " << snap.state;
  EXPECT_GT(known, 0) << "north so far is published while aligning";
  EXPECT_EQ(beyond, 0) << "of " << known << " reads; worst " << worst_ratio << " sigma";
  // Navigating on the north found.
  EXPECT_EQ(snap.status_flags & (ROTAHRS_FLAG_GYROCOMPASS | ROTAHRS_FLAG_HEADING_UNKNOWN), 0U);
  const double sigma_deg = snap.sigma_heading_rad * kRadToDeg;
  EXPECT_LT(sigma_deg, 10.0);
  EXPECT_LT(std::abs(wrap_deg(snap.heading_rad * kRadToDeg - kTruthHeadingDeg)), 3.0 * sigma_deg)
      << "heading " << snap.heading_rad * kRadToDeg << ", 1-sigma " << sigma_deg;
  std::cout << "[ gyrocompass over DDS ] " << known << " aligning reads with north, worst " << worst_ratio
            << " sigma; navigating " << wrap_deg(snap.heading_rad * kRadToDeg - kTruthHeadingDeg)
            << " deg off at a 1-sigma of " << sigma_deg << " deg\n";
  d.stop();
}

TEST(DaemonOutputs, RotahrsGetJsonEqualsTheSnapshot) {
  RunningDaemon d("get");
  ipc::SnapshotReader reader({.name = d.shm_name});
  ipc::Snapshot before{}, after{};
  ASSERT_TRUE(wait_snapshot(reader, before, is_running, 30s));
  ChildProcess get({ROTAHRS_CLI, "get", "--json", "--name", d.shm_name});
  std::string text;
  while (auto line = get.read_line(10s)) text += *line + "\n";
  ASSERT_EQ(get.wait_exit(), 0) << text;
  ASSERT_EQ(reader.read(after), ipc::ReadResult::kOk);

  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["result"], "ok");
  EXPECT_EQ(j["source"], "sim");
  EXPECT_EQ(j["state"], "running");
  EXPECT_EQ(j["mode"], "rotating");
  EXPECT_EQ(j["writer"]["pid"].get<std::uint64_t>(), static_cast<std::uint64_t>(d.child->pid()));
  const std::uint64_t outputs = j["counters"]["outputs"];
  EXPECT_GE(outputs, before.output_count);
  EXPECT_LE(outputs, after.output_count);
  const std::int64_t t_ns = j["t_ns"];
  EXPECT_GE(t_ns, before.t_ns);
  EXPECT_LE(t_ns, after.t_ns);
  // Static vehicle: the attitude read by the CLI equals ours and the simulator's.
  EXPECT_NEAR(j["pitch_deg"].get<double>(), after.pitch_rad * kRadToDeg, 1e-3);
  EXPECT_NEAR(j["roll_deg"].get<double>(), after.roll_rad * kRadToDeg, 1e-3);
  EXPECT_NEAR(j["heading_deg"].get<double>(), after.heading_rad * kRadToDeg, 1e-3);
  EXPECT_NEAR(j["pitch_deg"].get<double>(), 2.0, 0.1);
  EXPECT_NEAR(j["roll_deg"].get<double>(), -1.0, 0.1);
  EXPECT_NEAR(wrap_deg(j["heading_deg"].get<double>() - kTruthHeadingDeg), 0.0, 0.5);
  d.stop();
}

TEST(DaemonOutputs, CalibrateAgainstTheRunningDaemonRecoversTheInstallationAndWritesALoadableFile) {
  // 3-1-2 installation error of about 1 deg, vehicle level on a stand; short dwells.
  constexpr double kPitchDeg = 0.8, kRollDeg = -0.5, kYawDeg = 0.3;
  const std::string sim = "pitch_deg = 0.0\nroll_deg = 0.0\ninstall_pitch_deg = " + std::to_string(kPitchDeg) +
                          "\ninstall_roll_deg = " + std::to_string(kRollDeg) +
                          "\ninstall_yaw_deg = " + std::to_string(kYawDeg) + "\n";
  RunningDaemon d("cal", sim, "[calibration]\nsettle_s = 0.5\ndwell_s = 2.0\npeak_rate_deg_s = 90.0\n");
  ipc::SnapshotReader reader({.name = d.shm_name});
  ipc::Snapshot snap{};
  ASSERT_TRUE(wait_snapshot(reader, snap, is_running, 30s));

  ipc::DdsNode node(d.dds());
  ipc::DdsCommandClient client(node, "test-calibrate");
  const auto reply =
      client.wait_reply(client.send(ipc::CommandKind::kStartCalibration, 0.0, DDS_SECS(10)), DDS_SECS(10));
  ASSERT_TRUE(reply && reply->accepted) << (reply ? reply->reason : "no reply");
  ASSERT_TRUE(wait_snapshot(
      reader, snap, [](const ipc::Snapshot& s) { return s.state == ROTAHRS_STATE_CALIBRATING; }, 5s));
  // Progress while it runs: rising from 0 to 1, in the snapshot and on rotahrs/status.
  ipc::DdsSubscriber status(node, ipc::Topic::kStatus);
  double progress = 0.0, status_progress_max = 0.0;
  bool progress_monotonic = true, moves_seen = false;
  ASSERT_TRUE(wait_snapshot(
      reader, snap,
      [&](const ipc::Snapshot& s) {
        if (s.calibration_state == ROTAHRS_CAL_RUNNING) {
          progress_monotonic = progress_monotonic && s.calibration_progress >= progress - 1e-9;
          progress = s.calibration_progress;
          moves_seen = moves_seen || s.table_activity == ROTAHRS_TABLE_MOVING;
        }
        for (const auto& st : status.take<rotahrs_dds_Status>())
          if (st.calibration_state == rotahrs_dds_CAL_RUNNING)
            status_progress_max = std::max(status_progress_max, st.calibration_progress);
        return s.calibration_state == ROTAHRS_CAL_DONE || s.calibration_state == ROTAHRS_CAL_FAILED;
      },
      60s))
      << "calibration state " << snap.calibration_state;
  ASSERT_EQ(snap.calibration_state, std::uint64_t{ROTAHRS_CAL_DONE});
  EXPECT_TRUE(progress_monotonic);
  EXPECT_GT(progress, 0.9) << "the last progress seen while running";
  EXPECT_GT(status_progress_max, 0.3) << "rotahrs/status carries the progress";
  EXPECT_LE(status_progress_max, 1.0);
  EXPECT_TRUE(moves_seen) << "the table moves between calibration directions";
  EXPECT_DOUBLE_EQ(snap.calibration_progress, 1.0);
  ASSERT_TRUE(wait_snapshot(reader, snap, is_running, 10s)) << "back to navigating";
  // The new C_b_r is applied: the level stand reads level (it read the installation error before).
  EXPECT_NEAR(snap.pitch_rad * kRadToDeg, 0.0, 0.05);
  EXPECT_NEAR(snap.roll_rad * kRadToDeg, 0.0, 0.05);

  const rotahrs::storage::CalibrationRecord rec =
      rotahrs::storage::load_calibration(d.dir / "state" / "calibration.toml");
  const double k = 3.14159265358979323846 / 180.0;
  const Eigen::Matrix3d truth = (Eigen::AngleAxisd(kYawDeg * k, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(kPitchDeg * k, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(kRollDeg * k, Eigen::Vector3d::UnitY()))
                                    .toRotationMatrix();
  const double error_deg = Eigen::AngleAxisd(Eigen::Matrix3d(rec.result.C_b_r.transpose() * truth)).angle() / k;
  std::printf("calibration against the running daemon: C_b_r error %.4f deg (installation error %.3f deg)\n", error_deg,
              Eigen::AngleAxisd(truth).angle() / k);
  EXPECT_LT(error_deg, 0.05);
  d.stop();
}

// ---------------------------------------------------------------- ROS 2 diagnostics

namespace {

using Levels = std::array<ipc::DiagnosticLevel, 4>;  // IMU, table, estimator, outputs

// Every DiagnosticArray an independent participant (this process, its own
// DdsNode) receives for `seconds`, as the levels of its four statuses.
struct DiagnosticsLog {
  std::vector<Levels> levels;
  std::vector<ipc::DiagnosticArray> arrays;
};

DiagnosticsLog collect_diagnostics(ipc::DdsSubscriber& sub, std::chrono::seconds bound,
                                   const std::function<bool(const DiagnosticsLog&)>& done) {
  DiagnosticsLog log;
  const auto until = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < until && !done(log)) {
    sub.wait(DDS_MSECS(200));
    for (auto& a : sub.take_diagnostics()) {
      EXPECT_EQ(a.status.size(), 4u);
      if (a.status.size() != 4) continue;
      log.levels.push_back({a.status[0].level, a.status[1].level, a.status[2].level, a.status[3].level});
      log.arrays.push_back(std::move(a));
    }
  }
  return log;
}

bool all_ok(const Levels& l) {
  return std::all_of(l.begin(), l.end(), [](ipc::DiagnosticLevel v) { return v == ipc::DiagnosticLevel::kOk; });
}

// The first array whose `subsystem` (0 IMU .. 3 outputs) is ERROR, or end.
std::vector<Levels>::const_iterator first_error(const DiagnosticsLog& log, std::size_t subsystem) {
  return std::find_if(log.levels.begin(), log.levels.end(),
                      [&](const Levels& v) { return v[subsystem] == ipc::DiagnosticLevel::kError; });
}

// Done when `subsystem` was ERROR and a later array is all OK again.
std::function<bool(const DiagnosticsLog&)> error_then_ok(std::size_t subsystem) {
  return [subsystem](const DiagnosticsLog& l) {
    const auto err = first_error(l, subsystem);
    return err != l.levels.end() && std::any_of(err, l.levels.end(), all_ok);
  };
}

std::string levels_text(const DiagnosticsLog& log) {
  std::string t;
  for (const Levels& l : log.levels) {
    for (const auto v : l) t += std::to_string(static_cast<int>(v));
    t += ' ';
  }
  return t;
}

}  // namespace

TEST(DaemonDiagnostics, HealthyRunIsAllOkOnTheRos2TopicAndType) {
  RunningDaemon d("diag-ok");
  ipc::DdsNode node(d.dds());
  ipc::DdsSubscriber sub(node, ipc::Topic::kDiagnostics);
  // The ROS 2 names on the wire, as rmw_cyclonedds spells them.
  char name[64] = {}, type[96] = {};
  const dds_entity_t topic = dds_get_topic(sub.reader());
  ASSERT_GT(dds_get_name(topic, name, sizeof name), 0);
  EXPECT_STREQ(name, "rt/diagnostics");
  ASSERT_GT(dds_get_type_name(topic, type, sizeof type), 0);
  EXPECT_STREQ(type, "diagnostic_msgs::msg::dds_::DiagnosticArray_");

  // Navigating, then three all-OK arrays in a row (about 3 s at 1 Hz).
  const DiagnosticsLog log = collect_diagnostics(sub, 40s, [](const DiagnosticsLog& l) {
    const std::size_t n = l.levels.size();
    return n >= 3 && all_ok(l.levels[n - 1]) && all_ok(l.levels[n - 2]) && all_ok(l.levels[n - 3]);
  });
  std::printf("diagnostics levels (IMU table estimator outputs) per array: %s\n", levels_text(log).c_str());
  ASSERT_GE(log.levels.size(), 3u);
  EXPECT_TRUE(all_ok(log.levels.back())) << levels_text(log);
  for (const Levels& l : log.levels)
    for (const auto v : l) EXPECT_NE(v, ipc::DiagnosticLevel::kError) << levels_text(log);
  const ipc::DiagnosticArray& a = log.arrays.back();
  EXPECT_EQ(a.status[0].name, "rotahrs: IMU");
  EXPECT_EQ(a.status[1].name, "rotahrs: table");
  EXPECT_EQ(a.status[2].name, "rotahrs: estimator");
  EXPECT_EQ(a.status[3].name, "rotahrs: outputs");
  EXPECT_EQ(a.status[2].message, "navigating");
  const auto value = [](const ipc::DiagnosticStatus& s, const std::string& key) {
    for (const auto& [k, v] : s.values)
      if (k == key) return v;
    return std::string("<absent>");
  };
  EXPECT_EQ(value(a.status[2], "state"), "navigating");
  EXPECT_NEAR(std::stod(value(a.status[2], "heading_deg")), kTruthHeadingDeg, 0.5);
  EXPECT_GT(std::stoull(value(a.status[0], "samples")), 200u);
  EXPECT_EQ(value(a.status[0], "gaps"), "0");
  // Stamped with the wall clock (ROS time), within a few seconds of now.
  const auto now_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  EXPECT_NEAR(static_cast<double>(a.stamp_ns), static_cast<double>(now_ns), 5e9);
  d.stop();
}

// Runs the daemon with `fault` (a [fault] section) until `subsystem` was
// ERROR and then all four OK again; the arrays received, the first ERROR's index.
std::pair<DiagnosticsLog, std::size_t> diagnostics_of_fault(const char* name, const std::string& fault,
                                                            std::size_t subsystem) {
  RunningDaemon d(name, "", fault);
  ipc::DdsNode node(d.dds());
  ipc::DdsSubscriber sub(node, ipc::Topic::kDiagnostics);
  DiagnosticsLog log = collect_diagnostics(sub, 50s, error_then_ok(subsystem));
  d.stop();
  std::printf("diagnostics levels (IMU table estimator outputs) per array: %s\n", levels_text(log).c_str());
  const auto i = static_cast<std::size_t>(first_error(log, subsystem) - log.levels.begin());
  return {std::move(log), i};
}

TEST(DaemonDiagnostics, ImuGapIsAnImuAndEstimatorErrorThenOkAgain) {
  // 1.5 s without samples from 6 s: stale after 0.5 s, bridged when they return.
  const auto [log, i] = diagnostics_of_fault("diag-gap", "[fault]\nimu_gap_at_s = 6.0\nimu_gap_for_s = 1.5\n", 0);
  ASSERT_TRUE(error_then_ok(0)(log)) << levels_text(log);
  EXPECT_EQ(log.levels[i][2], ipc::DiagnosticLevel::kError) << "no estimate while the IMU is stale";
  EXPECT_EQ(log.arrays[i].status[0].message, "no IMU sample within imu.stale_timeout_s");
  // Before the gap the run was healthy.
  EXPECT_TRUE(std::any_of(log.levels.begin(), log.levels.begin() + static_cast<std::ptrdiff_t>(i), all_ok))
      << levels_text(log);
}

TEST(DaemonDiagnostics, StallIsATableErrorThenOkAgain) {
  const auto [log, i] = diagnostics_of_fault("diag-stall", "[fault]\nstall_at_s = 6.0\nstall_for_s = 2.0\n", 1);
  ASSERT_TRUE(error_then_ok(1)(log)) << levels_text(log);
  EXPECT_EQ(log.levels[i][0], ipc::DiagnosticLevel::kOk) << "the IMU is fine during a stall";
  EXPECT_EQ(log.arrays[i].status[1].message, "stall: the encoders do not follow the command");
}

// ---------------------------------------------------------------- NMEA 0183 to gpsd

TEST(DaemonNmea, GpsdDecodesTheHeadingFromTheUdpStream) {
  const char* gpsd = "/usr/sbin/gpsd";
  const char* gpspipe = "/usr/bin/gpspipe";
  if (::access(gpsd, X_OK) != 0 || ::access(gpspipe, X_OK) != 0)
    GTEST_SKIP() << "gpsd or gpspipe not installed (Debian packages gpsd, gpsd-clients; scripts/deps.sh installs them)";
  const int udp_port = free_loopback_port(SOCK_DGRAM), control_port = free_loopback_port(SOCK_STREAM);
  // gpsd on loopback only (no -G), in the foreground, not waiting for a client; bounded by our kill.
  ChildProcess gps(
      {gpsd, "-N", "-n", "-S", std::to_string(control_port), "udp://127.0.0.1:" + std::to_string(udp_port)});
  RunningDaemon d("nmea", "", "[nmea]\nrate_hz = 5.0\nudp_address = \"127.0.0.1:" + std::to_string(udp_port) + "\"\n",
                  "");
  std::this_thread::sleep_for(1s);  // gpsd listening
  ChildProcess pipe({gpspipe, "-w", "localhost:" + std::to_string(control_port)});
  nlohmann::json att;
  const auto until = std::chrono::steady_clock::now() + 40s;
  while (std::chrono::steady_clock::now() < until) {
    const std::optional<std::string> line = pipe.read_line(1000ms);
    if (!line) continue;
    const nlohmann::json j = nlohmann::json::parse(*line, nullptr, false);
    if (j.is_discarded() || j.value("class", "") != "ATT" || !j.contains("heading")) continue;
    att = j;
    break;
  }
  kill(pipe.pid(), SIGTERM);  // our children's own PIDs
  kill(gps.pid(), SIGTERM);
  d.stop();
  ASSERT_FALSE(att.is_null()) << "no ATT report with a heading from gpsd within 40 s";
  std::printf("gpsd ATT: %s\n", att.dump().c_str());
  // The simulator's vehicle heads 30 deg. gpsd 3.22 drops PASHR's pitch and
  // roll when the PASHR time advances (its reporting-cycle logic; docs/nmea.md).
  EXPECT_NEAR(att.value("heading", -1.0), kTruthHeadingDeg, 0.5);
}
