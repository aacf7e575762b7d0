// DDS outputs on loopback (CYCLONEDDS_URI is set by rotahrs_test): the
// publisher runs in another process (dds_peer); this process subscribes.
// On a DDS domain claimed for the test process (tests/support/isolation.hpp),
// never the default one, where a live rotahrsd would take the commands below.
// Also the pure parts: ROS naming, the Imu conversion, command round trips.
#include <unistd.h>

#include <gtest/gtest.h>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <thread>
#include <vector>

#include <dds/ddsi/ddsi_serdata.h>

#include "ipc/dds.hpp"
#include "tests/ipc/child_process.hpp"
#include "tests/ipc/dds_sample.hpp"
#include "tests/support/isolation.hpp"

namespace rotahrs::ipc {
namespace {

using namespace std::chrono_literals;
using test::ChildProcess;
using test::make_dds_snapshot;

constexpr std::uint64_t kSamples = 50;

// Claimed once per test process (ctest runs one test a process), held until it exits.
dds_domainid_t test_domain() {
  static const rotahrs::test::DdsDomain claim;
  return static_cast<dds_domainid_t>(claim.id());
}

std::string unique(const std::string& what) { return "rotahrs_test_" + std::to_string(getpid()) + "_" + what; }

void expect_attitude_equals(const rotahrs_dds_Attitude& got, const Snapshot& s) {
  EXPECT_EQ(got.t_ns, s.t_ns);
  EXPECT_EQ(got.output_count, s.output_count);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(got.q_d_n[k], s.q_d_n[k]);
  EXPECT_EQ(got.pitch_rad, s.pitch_rad);
  EXPECT_EQ(got.roll_rad, s.roll_rad);
  EXPECT_EQ(got.heading_rad, s.heading_rad);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(got.w_nd_d_rad_s[k], s.w_nd_d_rad_s[k]);
    EXPECT_EQ(got.accel_d_m_s2[k], s.accel_d_m_s2[k]);
  }
  EXPECT_EQ(got.sigma_pitch_rad, s.sigma_pitch_rad);
  EXPECT_EQ(got.sigma_roll_rad, s.sigma_roll_rad);
  EXPECT_EQ(got.sigma_heading_rad, s.sigma_heading_rad);
  EXPECT_EQ(got.table_az_rad, s.table_az_rad);
  EXPECT_EQ(got.table_ay_rad, s.table_ay_rad);
  EXPECT_EQ(static_cast<std::uint64_t>(got.state), s.state);
  EXPECT_EQ(got.status_flags, s.status_flags);
}

TEST(DdsLoopback, AttitudeFromAnotherProcessMatchesTheSnapshot) {
  const rotahrs::test::ShmSegment segment(unique("dds_attitude"));
  const std::string ros_topic = "/" + unique("att") + "/imu";
  DdsNode node({.domain_id = test_domain(), .ros_imu_topic = ros_topic, .imu_frame_id = "unused"});
  DdsSubscriber attitude(node, Topic::kAttitude);
  DdsSubscriber imu(node, Topic::kRosImu);  // the peer waits for both readers

  ChildProcess peer(
      {ROTAHRS_DDS_PEER, ros_topic, "base_test", segment, std::to_string(kSamples), std::to_string(test_domain())});
  ASSERT_EQ(peer.read_line(20s), "ready");

  // 1. Collect until the last sample arrives (capped).
  std::map<std::uint64_t, rotahrs_dds_Attitude> received;
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (!received.count(kSamples) && std::chrono::steady_clock::now() < end) {
    attitude.wait(DDS_MSECS(200));
    for (const auto& a : attitude.take<rotahrs_dds_Attitude>()) received[a.output_count] = a;
  }
  ASSERT_TRUE(received.count(kSamples)) << "got " << received.size() << " samples, not the last one";
  EXPECT_GE(received.size(), kSamples / 2) << "keep-last 1 may drop some under load, not most";

  // 2. Every sample is exactly what the publisher derived from its snapshot.
  for (const auto& [i, a] : received) {
    SCOPED_TRACE("sample " + std::to_string(i));
    expect_attitude_equals(a, make_dds_snapshot(i));
  }

  // 3. And the publisher's shared-memory snapshot holds the same last sample.
  SnapshotReader reader({.name = segment.name()});
  Snapshot shm{};
  ASSERT_EQ(reader.read(shm), ReadResult::kOk);
  expect_attitude_equals(received[kSamples], shm);
  peer.kill_hard();
  peer.wait_exit();
}

TEST(DdsLoopback, ImuTopicHasTheRos2WireNamesAndContent) {
  const rotahrs::test::ShmSegment segment(unique("dds_imu"));
  const std::string ros_topic = "/" + unique("imu") + "/imu";
  DdsNode node({.domain_id = test_domain(), .ros_imu_topic = ros_topic, .imu_frame_id = "unused"});
  DdsSubscriber attitude(node, Topic::kAttitude);
  DdsSubscriber imu(node, Topic::kRosImu);

  // A reader of the builtin publication topic sees what any DDS participant
  // (e.g. ROS 2) discovers, independent of our own naming code.
  const dds_entity_t publications =
      dds_create_reader(node.participant(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  ASSERT_GT(publications, 0);

  ChildProcess peer(
      {ROTAHRS_DDS_PEER, ros_topic, "base_test", segment, std::to_string(kSamples), std::to_string(test_domain())});
  ASSERT_EQ(peer.read_line(20s), "ready");

  bool found = false;
  std::string type_name;
  std::vector<RosImu> msgs;
  const auto end = std::chrono::steady_clock::now() + 30s;
  while ((!found || msgs.empty()) && std::chrono::steady_clock::now() < end) {
    void* samples[8] = {};
    dds_sample_info_t infos[8];
    const dds_return_t n = dds_take(publications, samples, infos, 8, 8);
    ASSERT_GE(n, 0);
    for (dds_return_t k = 0; k < n; ++k) {
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[k]);
      if (infos[k].valid_data && std::string(ep->topic_name) == "rt" + ros_topic) {
        found = true;
        type_name = ep->type_name;
      }
    }
    if (n > 0) {
      ASSERT_EQ(dds_return_loan(publications, samples, n), DDS_RETCODE_OK);
    }
    imu.wait(DDS_MSECS(100));
    for (auto& m : imu.take_ros_imu()) msgs.push_back(std::move(m));
  }
  ASSERT_TRUE(found) << "no publication on rt" << ros_topic;
  EXPECT_EQ(type_name, "sensor_msgs::msg::dds_::Imu_");
  ASSERT_FALSE(msgs.empty());

  // Content: ROS yaw (ENU, about up, from east) = 90 deg - compass heading.
  for (const RosImu& m : msgs) {
    EXPECT_EQ(m.frame_id, "base_test");
    const auto& q = m.msg.orientation;
    EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0, 1e-12);
    const double yaw = std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
    // Which sample this is: heading grows 0.1 rad per sample.
    bool matched = false;
    for (std::uint64_t i = 1; i <= kSamples && !matched; ++i) {
      const Snapshot s = make_dds_snapshot(i);
      if (m.msg.linear_acceleration.z != s.accel_d_m_s2[2]) continue;
      matched = true;
      EXPECT_NEAR(std::remainder(yaw - (M_PI / 2 - s.heading_rad), 2 * M_PI), 0.0, 1e-12);
      EXPECT_EQ(m.msg.angular_velocity.x, s.w_nd_d_rad_s[1]) << "forward rate";
      EXPECT_EQ(m.msg.angular_velocity.y, -s.w_nd_d_rad_s[0]) << "left rate";
      EXPECT_EQ(m.msg.linear_acceleration.x, s.accel_d_m_s2[1]);
      EXPECT_EQ(m.msg.orientation_covariance[8], s.sigma_heading_rad * s.sigma_heading_rad);
    }
    EXPECT_TRUE(matched);
  }
  peer.kill_hard();
  peer.wait_exit();
}

TEST(DdsNaming, RosTopicNamesMapToRtAndBadOnesAreRefused) {
  EXPECT_EQ(ros_topic_to_dds("/rotahrs/imu"), "rt/rotahrs/imu");
  EXPECT_EQ(ros_topic_to_dds("/imu"), "rt/imu");
  for (const char* bad : {"", "/", "imu", "/imu/", "//imu", "/im u", "/imu-1"}) {
    EXPECT_THROW(ros_topic_to_dds(bad), std::invalid_argument) << bad;
  }
  EXPECT_THROW(DdsNode({.domain_id = test_domain(), .ros_imu_topic = "no_slash", .imu_frame_id = "f"}),
               std::invalid_argument);
}

TEST(DdsQos, AttitudeReliableKeepLastStatusTransientLocal) {
  const auto get = [](Topic t) {
    dds_qos_t* q = topic_qos(t);
    dds_reliability_kind_t rel{};
    dds_duration_t blocking = 0;
    dds_durability_kind_t dur{};
    dds_history_kind_t hist{};
    int32_t depth = 0;
    EXPECT_TRUE(dds_qget_reliability(q, &rel, &blocking));
    EXPECT_TRUE(dds_qget_durability(q, &dur));
    EXPECT_TRUE(dds_qget_history(q, &hist, &depth));
    dds_delete_qos(q);
    return std::tuple{rel, dur, hist, depth};
  };
  EXPECT_EQ(get(Topic::kAttitude),
            std::tuple(DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 1));
  EXPECT_EQ(get(Topic::kRosImu),
            std::tuple(DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 10));
  EXPECT_EQ(get(Topic::kStatus),
            std::tuple(DDS_RELIABILITY_RELIABLE, DDS_DURABILITY_TRANSIENT_LOCAL, DDS_HISTORY_KEEP_LAST, 1));
}

TEST(DdsQos, BestEffortSensorDataReaderMatchesTheImuWriter) {
  // What `ros2 topic echo --qos-profile sensor_data` creates.
  DdsNode node({.domain_id = test_domain(), .ros_imu_topic = "/" + unique("qos") + "/imu", .imu_frame_id = "f"});
  DdsPublisher publisher(node, false);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 5);
  const dds_entity_t reader = dds_create_reader(node.participant(), node.topic(Topic::kRosImu), q, nullptr);
  dds_delete_qos(q);
  ASSERT_GT(reader, 0);
  EXPECT_TRUE(wait_for_readers(publisher.writer(Topic::kRosImu), 1, DDS_SECS(10)));
}

// Classic CDR (XCDR1, little-endian) written by hand from the OMG CDR rules:
// primitives aligned to their size relative to the body (after the 4-byte
// encapsulation header), strings as uint32 length with the NUL, then bytes.
// This is what ROS 2's rmw_cyclonedds reads and writes for sensor_msgs/Imu.
class ClassicCdr {
 public:
  ClassicCdr() : bytes_{0x00, 0x01, 0x00, 0x00} {}  // CDR_LE, options 0
  template <class T>
  void put(T v) {
    while ((bytes_.size() - 4) % sizeof(T) != 0) bytes_.push_back(0);
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));  // the host is little-endian (x86-64, AArch64)
    bytes_.insert(bytes_.end(), b, b + sizeof(T));
  }
  void put_string(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size() + 1));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    bytes_.push_back(0);
  }
  void put_vector3(const geometry_msgs_msg_dds__Vector3_& v) {
    put(v.x);
    put(v.y);
    put(v.z);
  }
  const std::vector<unsigned char>& bytes() const { return bytes_; }

 private:
  std::vector<unsigned char> bytes_;
};

TEST(DdsLoopback, ImuOnTheWireIsTheClassicCdrRos2Reads) {
  DdsNode node({.domain_id = test_domain(), .ros_imu_topic = "/" + unique("cdr") + "/imu", .imu_frame_id = "imu_link"});
  DdsPublisher publisher(node, false);
  DdsSubscriber imu(node, Topic::kRosImu);
  ASSERT_TRUE(wait_for_readers(publisher.writer(Topic::kRosImu), 1, DDS_SECS(10)));
  publisher.publish_ros_imu(make_dds_snapshot(5));
  ASSERT_TRUE(imu.wait(DDS_SECS(10)));

  // The serialized sample as it travelled, then the same sample deserialized.
  ddsi_serdata* serdata = nullptr;
  dds_sample_info_t info{};
  ASSERT_EQ(dds_readcdr(imu.reader(), &serdata, 1, &info, DDS_ANY_STATE), 1);
  std::vector<unsigned char> wire(ddsi_serdata_size(serdata));
  ddsi_serdata_to_ser(serdata, 0, wire.size(), wire.data());
  ddsi_serdata_unref(serdata);
  const std::vector<RosImu> msgs = imu.take_ros_imu();
  ASSERT_EQ(msgs.size(), 1U);
  const sensor_msgs_msg_dds__Imu_& m = msgs[0].msg;

  ClassicCdr cdr;  // sensor_msgs/msg/Imu field by field
  cdr.put(m.header.stamp.sec);
  cdr.put(m.header.stamp.nanosec);
  cdr.put_string("imu_link");
  cdr.put(m.orientation.x);
  cdr.put(m.orientation.y);
  cdr.put(m.orientation.z);
  cdr.put(m.orientation.w);
  for (double c : m.orientation_covariance) cdr.put(c);
  cdr.put_vector3(m.angular_velocity);
  for (double c : m.angular_velocity_covariance) cdr.put(c);
  cdr.put_vector3(m.linear_acceleration);
  for (double c : m.linear_acceleration_covariance) cdr.put(c);
  const std::vector<unsigned char>& expected = cdr.bytes();
  ASSERT_GE(wire.size(), expected.size());
  // Cyclone may pad the serialized size to a multiple of 4 (the options field says how much).
  EXPECT_LT(wire.size() - expected.size(), 4U);
  EXPECT_EQ(std::vector<unsigned char>(wire.begin(), wire.begin() + static_cast<std::ptrdiff_t>(expected.size())),
            expected)
      << "encapsulation " << int{wire[0]} << " " << int{wire[1]} << " (0 1 = CDR_LE, 0 7 = XCDR2 LE)";
  EXPECT_NE(m.orientation.w, 0.0) << "a real sample, not zeros";
}

TEST(DdsStatus, LateSubscriberGetsTheLastStatus) {
  DdsNode node({.domain_id = test_domain(), .ros_imu_topic = "/" + unique("status") + "/imu", .imu_frame_id = "f"});
  DdsPublisher publisher(node, false);
  Snapshot s = make_dds_snapshot(3);
  s.calibration_state = ROTAHRS_CAL_RUNNING;
  s.calibration_progress = 0.375;
  publisher.publish_status(s, 7, "calibrating step 2 of 16");
  DdsSubscriber late(node, Topic::kStatus);  // created after the write
  std::vector<rotahrs_dds_Status> got;
  for (int k = 0; k < 100 && got.empty(); ++k) {
    late.wait(DDS_MSECS(100));
    got = late.take<rotahrs_dds_Status>();
  }
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].writer_generation, 7U);
  EXPECT_EQ(got[0].calibration_state, rotahrs_dds_CAL_RUNNING);
  EXPECT_EQ(got[0].calibration_progress, 0.375);
  EXPECT_EQ(got[0].imu_samples, s.imu_samples);
  EXPECT_STREQ(got[0].detail, "calibrating step 2 of 16");
}

TEST(DdsConversion, RosImuIsInRep103Axes) {
  Snapshot s{};
  s.q_d_n[0] = 1.0;         // vehicle axes = ENU: facing north
  s.w_nd_d_rad_s[0] = 1.0;  // about the vehicle's right axis
  s.accel_d_m_s2[2] = 9.8;
  s.t_ns = 2'500'000'000;
  const auto m = to_ros_imu(s, "base", 1'000'000'000);
  // Facing north is ROS yaw +90 deg (ENU); right-axis rate is -y (left) in FLU.
  EXPECT_NEAR(m.orientation.w, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(m.orientation.z, std::sqrt(0.5), 1e-15);
  EXPECT_EQ(m.angular_velocity.x, 0.0);
  EXPECT_EQ(m.angular_velocity.y, -1.0);
  EXPECT_EQ(m.linear_acceleration.z, 9.8);
  EXPECT_EQ(m.header.stamp.sec, 3);
  EXPECT_EQ(m.header.stamp.nanosec, 500'000'000U);
  EXPECT_STREQ(m.header.frame_id, "base");
}

// The daemon's command loop in miniature: take, validate, reply. Shows the
// reply path and that rejected commands leave the handler running.
TEST(DdsCommands, InvalidCommandsAreRejectedWithAReasonAndTheHandlerKeepsGoing) {
  const std::string ros_topic = "/" + unique("cmd") + "/imu";
  DdsNode daemon_node({.domain_id = test_domain(), .ros_imu_topic = ros_topic, .imu_frame_id = "f"});
  DdsPublisher daemon(daemon_node, false);
  std::atomic<bool> stop{false};
  std::atomic<int> handled{0};
  std::thread handler([&] {
    DaemonStateView state{.state = ROTAHRS_STATE_RUNNING, .mode = ROTAHRS_MODE_ROTATING};
    while (!stop) {
      while (auto cmd = daemon.take_command()) {
        const CommandVerdict verdict = validate_command(*cmd, state);
        if (verdict.accepted && cmd->kind == CommandKind::kPark) state.state = ROTAHRS_STATE_PARKED;
        daemon.reply(*cmd, verdict, state.state);
        ++handled;
      }
      std::this_thread::sleep_for(2ms);
    }
  });

  DdsNode client_node({.domain_id = test_domain(), .ros_imu_topic = ros_topic, .imu_frame_id = "f"});
  DdsCommandClient client(client_node, "test-client");
  const auto ask = [&](CommandKind kind, double heading) {
    const std::uint64_t id = client.send(kind, heading, DDS_SECS(10));
    return client.wait_reply(id, DDS_SECS(10));
  };
  std::optional<CommandReply> out_of_range, wrong_state, malformed, park, resume;
  try {
    out_of_range = ask(CommandKind::kSetHeading, 400.0);
    wrong_state = ask(CommandKind::kResume, 0.0);
    // Cyclone will not serialise an out-of-range enum, so a client cannot send
    // one; a malformed request that does travel: request id 0, raw writer.
    EXPECT_THROW(client.send(static_cast<CommandKind>(17), 0.0, DDS_SECS(1)), std::invalid_argument);
    const dds_entity_t raw =
        dds_create_writer(client_node.participant(), client_node.topic(Topic::kCommand), nullptr, nullptr);
    EXPECT_GT(raw, 0);
    EXPECT_TRUE(wait_for_readers(raw, 1, DDS_SECS(10)));
    rotahrs_dds_Command bad{};
    std::strcpy(bad.client_id, "test-client");
    bad.request_id = 0;
    bad.kind = rotahrs_dds_CMD_PARK;
    EXPECT_EQ(dds_write(raw, &bad), DDS_RETCODE_OK);
    malformed = client.wait_reply(0, DDS_SECS(10));
    park = ask(CommandKind::kPark, 0.0);
    resume = ask(CommandKind::kResume, 0.0);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
  stop = true;
  handler.join();

  ASSERT_TRUE(out_of_range && wrong_state && malformed && park && resume);
  EXPECT_FALSE(out_of_range->accepted);
  EXPECT_NE(out_of_range->reason.find("heading_deg"), std::string::npos) << out_of_range->reason;
  EXPECT_EQ(out_of_range->state_after, std::uint64_t{ROTAHRS_STATE_RUNNING}) << "a rejection changes nothing";
  EXPECT_FALSE(wrong_state->accepted);
  EXPECT_NE(wrong_state->reason.find("parked"), std::string::npos) << wrong_state->reason;
  EXPECT_FALSE(malformed->accepted);
  EXPECT_NE(malformed->reason.find("malformed"), std::string::npos) << malformed->reason;
  EXPECT_TRUE(park->accepted) << park->reason;
  EXPECT_EQ(park->state_after, std::uint64_t{ROTAHRS_STATE_PARKED});
  EXPECT_TRUE(resume->accepted) << resume->reason;
  EXPECT_EQ(handled.load(), 5);
}

}  // namespace
}  // namespace rotahrs::ipc
