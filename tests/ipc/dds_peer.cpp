// The publishing process of the DDS integration tests: the daemon's output
// path in miniature (snapshot + DDS topics from the same data).
//   dds_peer ROS_TOPIC FRAME_ID SEGMENT N DOMAIN
// (DOMAIN: the DDS domain id the test claimed.)
// Waits (capped) for a subscriber, publishes samples 1..N of
// make_dds_snapshot every 20 ms to the snapshot and to attitude + Imu, then
// lingers so reliable delivery completes. Prints "ready" and "done".
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "ipc/dds.hpp"
#include "ipc/snapshot.hpp"
#include "tests/ipc/dds_sample.hpp"

namespace ipc = rotahrs::ipc;

int main(int argc, char** argv) try {
  // 1. Arguments.
  if (argc != 6) {
    std::fprintf(stderr, "usage: dds_peer ROS_TOPIC FRAME_ID SEGMENT N DOMAIN\n");
    return 2;
  }
  const std::uint64_t n = std::strtoull(argv[4], nullptr, 10);
  const auto domain = static_cast<dds_domainid_t>(std::strtoul(argv[5], nullptr, 10));

  // 2. Outputs, as the daemon sets them up.
  ipc::SnapshotWriter snapshot({.name = argv[3], .mode = 0600, .group = {}});
  ipc::DdsNode node({.domain_id = domain, .ros_imu_topic = argv[1], .imu_frame_id = argv[2], .config_xml = {}});
  ipc::DdsPublisher publisher(node, false);
  std::printf("ready\n");
  std::fflush(stdout);

  // 3. Wait for the test's readers (capped), then publish.
  if (!ipc::wait_for_readers(publisher.writer(ipc::Topic::kAttitude), 1, DDS_SECS(20)) ||
      !ipc::wait_for_readers(publisher.writer(ipc::Topic::kRosImu), 1, DDS_SECS(20))) {
    std::fprintf(stderr, "dds_peer: no subscriber matched within 20 s\n");
    return 1;
  }
  for (std::uint64_t i = 1; i <= n; ++i) {
    const ipc::Snapshot s = ipc::test::make_dds_snapshot(i);
    snapshot.publish(s);
    publisher.publish_attitude(s);
    publisher.publish_ros_imu(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::printf("done\n");
  std::fflush(stdout);

  // 4. Linger (capped) so the subscriber can also read the final snapshot.
  for (int k = 0; k < 100; ++k) {
    snapshot.heartbeat();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "dds_peer: %s\n", e.what());
  return 1;
}
