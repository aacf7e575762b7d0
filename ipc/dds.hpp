#pragma once
// Cyclone DDS outputs over the C API: one participant, the rotahrs topics and
// the ROS 2 sensor_msgs/msg/Imu topic, QoS chosen per topic in one place
// (topic_qos, documented in docs/dds.md).
//
// dds_write serialises, allocates and sends on the calling thread: every
// DdsPublisher call belongs to the daemon's non-real-time publisher thread,
// fed from the estimator through a ring. Every Cyclone return code is checked;
// failures throw DdsError naming the call and the topic.
#include <dds/dds.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "idl/ros2_diagnostics.h"
#include "idl/ros2_imu.h"
#include "idl/rotahrs.h"
#include "ipc/commands.hpp"
#include "ipc/snapshot.hpp"
#include "ipc/topics.hpp"

namespace rotahrs::ipc {

struct DdsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ROS 2 diagnostic_msgs/msg/DiagnosticStatus levels (the msg's byte constants).
enum class DiagnosticLevel : std::uint8_t { kOk = 0, kWarn = 1, kError = 2, kStale = 3 };
const char* to_string(DiagnosticLevel level);
// One DiagnosticStatus in C++ form; the DDS sample borrows its strings.
struct DiagnosticStatus {
  DiagnosticLevel level = DiagnosticLevel::kOk;
  std::string name, message, hardware_id;
  std::vector<std::pair<std::string, std::string>> values;  // KeyValue key, value
};
struct DiagnosticArray {
  std::int64_t stamp_ns = 0;  // header.stamp, CLOCK_REALTIME ns
  std::string frame_id;
  std::vector<DiagnosticStatus> status;
};

struct DdsSettings {
  dds_domainid_t domain_id = DDS_DOMAIN_DEFAULT;
  std::string ros_imu_topic = "/rotahrs/imu";  // ROS 2 name; "rt/rotahrs/imu" on the wire
  std::string imu_frame_id = "rotahrs_base";   // header.frame_id of the Imu messages
  // Cyclone XML for this node's own domain instance (dds_create_domain; needs
  // an explicit domain_id); empty = the process's (CYCLONEDDS_URI). Tests give
  // each secure identity its own this way.
  std::string config_xml{};
};

// The QoS of a topic, used for its topic, writers and readers alike. Caller
// deletes with dds_delete_qos.
dds_qos_t* topic_qos(Topic topic);

// Pure conversions (unit-tested). The ROS message is in REP-103 axes
// (body x forward, y left, z up; world ENU), converted from the vehicle's
// right-forward-up axes; stamp = t_ns + realtime_minus_monotonic_ns.
rotahrs_dds_Attitude to_dds_attitude(const Snapshot& snapshot);
sensor_msgs_msg_dds__Imu_ to_ros_imu(const Snapshot& snapshot, const char* frame_id,
                                     std::int64_t realtime_minus_monotonic_ns);
rotahrs_dds_Status to_dds_status(const Snapshot& snapshot, std::uint64_t writer_generation, std::string_view detail);
// A command sample as taken off the wire, and the reply to it (text cut to its IDL bound).
Command from_dds_command(const rotahrs_dds_Command& sample);
rotahrs_dds_CommandReply to_dds_reply(const Command& command, const CommandVerdict& verdict, rotahrs_state state_after);

// The participant and its topics; deleting it deletes every entity under it.
class DdsNode {
 public:
  explicit DdsNode(DdsSettings settings = {});
  ~DdsNode();
  DdsNode(const DdsNode&) = delete;
  DdsNode& operator=(const DdsNode&) = delete;

  dds_entity_t participant() const { return participant_; }
  dds_entity_t topic(Topic topic);  // created on first use
  std::string topic_name(Topic topic) const;
  const DdsSettings& settings() const { return settings_; }

 private:
  DdsSettings settings_;
  dds_entity_t domain_ = 0;  // only with settings_.config_xml
  dds_entity_t participant_ = 0;
  dds_entity_t topics_[7] = {};
};

// Writer-side count of matched readers (tests and clients wait on it).
bool wait_for_readers(dds_entity_t writer, std::uint32_t count, dds_duration_t timeout);

// The daemon's side. All calls from the publisher thread only.
class DdsPublisher {
 public:
  DdsPublisher(DdsNode& node, bool with_imu_raw, bool with_diagnostics = false);

  void publish_attitude(const Snapshot& snapshot);
  void publish_ros_imu(const Snapshot& snapshot);
  void publish_imu_raw(const rotahrs_dds_ImuRaw& sample);  // throws if built without it
  void publish_status(const Snapshot& snapshot, std::uint64_t writer_generation, std::string_view detail);
  // rt/diagnostics, stamped now (CLOCK_REALTIME); throws if built without it.
  void publish_diagnostics(const std::vector<DiagnosticStatus>& status);

  // Next received command, if any; the caller validates (validate_command),
  // acts on it if accepted, then calls reply() in every case.
  std::optional<Command> take_command();
  void reply(const Command& command, const CommandVerdict& verdict, rotahrs_state state_after);

  dds_entity_t writer(Topic topic) const;

 private:
  DdsNode& node_;
  dds_entity_t attitude_ = 0, ros_imu_ = 0, imu_raw_ = 0, status_ = 0, reply_ = 0, diagnostics_ = 0;
  dds_entity_t command_reader_ = 0;
};

template <class T>
struct TopicOf;
template <>
struct TopicOf<rotahrs_dds_Attitude> {
  static constexpr Topic value = Topic::kAttitude;
};
template <>
struct TopicOf<rotahrs_dds_ImuRaw> {
  static constexpr Topic value = Topic::kImuRaw;
};
template <>
struct TopicOf<rotahrs_dds_Status> {
  static constexpr Topic value = Topic::kStatus;
};
template <>
struct TopicOf<rotahrs_dds_Command> {
  static constexpr Topic value = Topic::kCommand;
};
template <>
struct TopicOf<rotahrs_dds_CommandReply> {
  static constexpr Topic value = Topic::kCommandReply;
};

struct RosImu {
  sensor_msgs_msg_dds__Imu_ msg{};  // msg.header.frame_id is null: use frame_id
  std::string frame_id;
};

// A reader on one topic, for tests, benchmarks and `rotahrs dds-echo`.
class DdsSubscriber {
 public:
  DdsSubscriber(DdsNode& node, Topic topic);
  ~DdsSubscriber();
  DdsSubscriber(const DdsSubscriber&) = delete;
  DdsSubscriber& operator=(const DdsSubscriber&) = delete;

  // True when data arrived within the timeout.
  bool wait(dds_duration_t timeout);

  // Takes everything available. T must be the topic's type (checked).
  template <class T>
  std::vector<T> take() {
    static_assert(std::is_trivially_copyable_v<T>, "rotahrs types have bounded strings only");
    check_topic(TopicOf<T>::value);
    std::vector<T> out;
    take_raw([](const void* sample,
                void* vec) { static_cast<std::vector<T>*>(vec)->push_back(*static_cast<const T*>(sample)); },
             &out);
    return out;
  }
  std::vector<RosImu> take_ros_imu();
  std::vector<DiagnosticArray> take_diagnostics();

  dds_entity_t reader() const { return reader_; }

 private:
  // Takes all available samples, calls consume(sample, context) for each valid one.
  void take_raw(void (*consume)(const void* sample, void* context), void* context);
  void check_topic(Topic expected) const;

  Topic topic_;
  dds_entity_t reader_ = 0;
  dds_entity_t waitset_ = 0;
};

// The client's side of commands (`rotahrs cmd ...`).
struct CommandReply {
  std::uint64_t request_id = 0;
  bool accepted = false;
  std::string reason;
  std::uint64_t state_after = 0;
};

class DdsCommandClient {
 public:
  DdsCommandClient(DdsNode& node, std::string client_id);
  // Waits up to `match_timeout` for the daemon's command reader, then sends;
  // returns the request id (fresh, non-zero). Throws DdsError if no daemon,
  // std::invalid_argument for a kind that does not exist.
  std::uint64_t send(CommandKind kind, double heading_deg, dds_duration_t match_timeout);
  // The reply to `request_id`, or nullopt after the timeout.
  std::optional<CommandReply> wait_reply(std::uint64_t request_id, dds_duration_t timeout);

 private:
  std::string client_id_;
  std::uint64_t next_request_id_;
  dds_entity_t writer_ = 0;
  DdsSubscriber replies_;
};

}  // namespace rotahrs::ipc
