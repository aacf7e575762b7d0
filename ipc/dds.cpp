#include "ipc/dds.hpp"

#include "ipc/security.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <random>
#include <thread>

namespace rotahrs::ipc {
namespace {

// The IDL's enums (as idlc generates them) are the snapshot's lists
// (ipc/snapshot_enums.hpp), value for value: a state or calibration state
// crosses from the snapshot to DDS by a plain cast below.
ROTAHRS_ASSERT_LIST(rotahrs_dds_SystemState, ROTAHRS_STATE_LIST, rotahrs_dds_STATE_)
ROTAHRS_ASSERT_LIST(rotahrs_dds_CalibrationState, ROTAHRS_CAL_LIST, rotahrs_dds_CAL_)
ROTAHRS_ASSERT_LIST(rotahrs_dds_DataSource, ROTAHRS_SOURCE_LIST, rotahrs_dds_SOURCE_)
// Command kinds cross by a cast too, both ways (a malformed kind is kept and rejected).
#define ROTAHRS_COMMAND_KIND_PAIRS(X)                                  \
  X(CommandKind::kSetHeading, rotahrs_dds_CMD_SET_HEADING)             \
  X(CommandKind::kStartCalibration, rotahrs_dds_CMD_START_CALIBRATION) \
  X(CommandKind::kPark, rotahrs_dds_CMD_PARK)                          \
  X(CommandKind::kResume, rotahrs_dds_CMD_RESUME) X(CommandKind::kGyrocompass, rotahrs_dds_CMD_GYROCOMPASS)
ROTAHRS_ASSERT_TWINS(CommandKind, rotahrs_dds_CommandKind, ROTAHRS_COMMAND_KIND_PAIRS)

// Every Cyclone call goes through here: a negative return is an error code.
dds_return_t check(dds_return_t rc, const std::string& what) {
  if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    throw DdsError(std::string("DDS ")
                       .append(what)
                       .append(": ")
                       .append(dds_strretcode(rc))
                       .append(" (this identity's signed permissions do not grant it: docs/security.md, \"Roles\")"));
  }
  if (rc < 0) throw DdsError("DDS " + what + ": " + dds_strretcode(rc));
  return rc;
}

struct Qos {
  dds_qos_t* qos;
  explicit Qos(Topic topic) : qos(topic_qos(topic)) {}
  ~Qos() { dds_delete_qos(qos); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
};

const dds_topic_descriptor_t* descriptor(Topic topic) {
  switch (topic) {
    case Topic::kAttitude:
      return &rotahrs_dds_Attitude_desc;
    case Topic::kImuRaw:
      return &rotahrs_dds_ImuRaw_desc;
    case Topic::kStatus:
      return &rotahrs_dds_Status_desc;
    case Topic::kCommand:
      return &rotahrs_dds_Command_desc;
    case Topic::kCommandReply:
      return &rotahrs_dds_CommandReply_desc;
    case Topic::kRosImu:
      return &sensor_msgs_msg_dds__Imu__desc;
    case Topic::kDiagnostics:
      return &diagnostic_msgs_msg_dds__DiagnosticArray__desc;
  }
  throw DdsError("DDS: unknown topic");
}

std::int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

template <std::size_t N>
void copy_bounded(char (&dst)[N], std::string_view src) {
  const std::size_t n = std::min(src.size(), N - 1);
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

dds_entity_t make_writer(DdsNode& node, Topic topic) {
  Qos qos(topic);
  return check(dds_create_writer(node.participant(), node.topic(topic), qos.qos, nullptr),
               "create_writer(" + node.topic_name(topic) + ")");
}

}  // namespace

const char* to_string(DiagnosticLevel level) {
  switch (level) {
    case DiagnosticLevel::kOk:
      return "OK";
    case DiagnosticLevel::kWarn:
      return "WARN";
    case DiagnosticLevel::kError:
      return "ERROR";
    case DiagnosticLevel::kStale:
      return "STALE";
  }
  return "unknown";
}

dds_qos_t* topic_qos(Topic topic) {
  // Rationale per topic in docs/dds.md. Reliable writers serve both reliable
  // and best-effort (ROS sensor-data) readers; keep-last never blocks the writer.
  dds_qos_t* qos = dds_create_qos();
  if (qos == nullptr) throw DdsError("DDS create_qos: out of memory");
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  switch (topic) {
    case Topic::kAttitude:
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case Topic::kImuRaw:
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 16);
      break;
    case Topic::kRosImu:
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 10);
      break;  // ROS default depth
    case Topic::kStatus:
      dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case Topic::kDiagnostics:
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 10);
      break;  // ROS default depth, as diagnostic_updater and the aggregator use
    case Topic::kCommand:
    case Topic::kCommandReply:
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 16);
      break;
  }
  return qos;
}

rotahrs_dds_Attitude to_dds_attitude(const Snapshot& s) {
  rotahrs_dds_Attitude a{};
  a.t_ns = s.t_ns;
  a.output_count = s.output_count;
  std::copy(std::begin(s.q_d_n), std::end(s.q_d_n), std::begin(a.q_d_n));
  a.pitch_rad = s.pitch_rad;
  a.roll_rad = s.roll_rad;
  a.heading_rad = s.heading_rad;
  std::copy(std::begin(s.w_nd_d_rad_s), std::end(s.w_nd_d_rad_s), std::begin(a.w_nd_d_rad_s));
  std::copy(std::begin(s.accel_d_m_s2), std::end(s.accel_d_m_s2), std::begin(a.accel_d_m_s2));
  a.sigma_pitch_rad = s.sigma_pitch_rad;
  a.sigma_roll_rad = s.sigma_roll_rad;
  a.sigma_heading_rad = s.sigma_heading_rad;
  a.table_az_rad = s.table_az_rad;
  a.table_ay_rad = s.table_ay_rad;
  a.state = static_cast<rotahrs_dds_SystemState>(s.state);
  a.status_flags = s.status_flags;
  a.source = static_cast<rotahrs_dds_DataSource>(s.source);
  return a;
}

sensor_msgs_msg_dds__Imu_ to_ros_imu(const Snapshot& s, const char* frame_id,
                                     std::int64_t realtime_minus_monotonic_ns) {
  sensor_msgs_msg_dds__Imu_ m{};
  const std::int64_t stamp_ns = s.t_ns + realtime_minus_monotonic_ns;
  m.header.stamp.sec = static_cast<std::int32_t>(stamp_ns / 1'000'000'000);
  m.header.stamp.nanosec = static_cast<std::uint32_t>(stamp_ns % 1'000'000'000);
  m.header.frame_id = const_cast<char*>(frame_id);  // dds_write only reads it
  // REP-103 body (forward-left-up) from ours (right-forward-up): q_flu_n =
  // q_d_n * Rz(+90 deg); vectors v_flu = (v_y, -v_x, v_z).
  const double c = std::sqrt(0.5);
  const double w = s.q_d_n[0], x = s.q_d_n[1], y = s.q_d_n[2], z = s.q_d_n[3];
  m.orientation.w = c * (w - z);
  m.orientation.x = c * (x + y);
  m.orientation.y = c * (y - x);
  m.orientation.z = c * (z + w);
  // Roll is about forward (x_flu), pitch about left (y_flu), heading about up.
  m.orientation_covariance[0] = s.sigma_roll_rad * s.sigma_roll_rad;
  m.orientation_covariance[4] = s.sigma_pitch_rad * s.sigma_pitch_rad;
  m.orientation_covariance[8] = s.sigma_heading_rad * s.sigma_heading_rad;
  m.angular_velocity = {s.w_nd_d_rad_s[1], -s.w_nd_d_rad_s[0], s.w_nd_d_rad_s[2]};
  m.linear_acceleration = {s.accel_d_m_s2[1], -s.accel_d_m_s2[0], s.accel_d_m_s2[2]};
  // Rate and acceleration covariances stay 0: "unknown" in ROS terms.
  return m;
}

rotahrs_dds_Status to_dds_status(const Snapshot& s, std::uint64_t writer_generation, std::string_view detail) {
  rotahrs_dds_Status st{};
  st.t_ns = s.t_ns;
  st.writer_generation = writer_generation;
  st.state = static_cast<rotahrs_dds_SystemState>(s.state);
  st.mode = static_cast<std::uint32_t>(s.mode);
  st.calibration_state = static_cast<rotahrs_dds_CalibrationState>(s.calibration_state);
  st.calibration_progress = s.calibration_progress;
  st.status_flags = s.status_flags;
  st.imu_samples = s.imu_samples;
  st.imu_dropped = s.imu_dropped;
  st.encoder_samples = s.encoder_samples;
  st.outputs = s.output_count;
  st.commands_accepted = s.commands_accepted;
  st.commands_rejected = s.commands_rejected;
  copy_bounded(st.detail, detail);
  st.source = static_cast<rotahrs_dds_DataSource>(s.source);
  return st;
}

// ---------------------------------------------------------------- node

DdsNode::DdsNode(DdsSettings settings) : settings_(std::move(settings)) {
  ros_topic_to_dds(settings_.ros_imu_topic);  // validate before creating anything
  // A secure configuration is checked first: Cyclone's own refusal of a bad
  // certificate or document is a bare "Error" here, naming no file.
  try {
    security::preflight(settings_.config_xml.empty() ? security::cyclone_config_from_env() : settings_.config_xml,
                        std::time(nullptr),
                        settings_.domain_id == DDS_DOMAIN_DEFAULT ? -1L : static_cast<long>(settings_.domain_id));
  } catch (const security::SecurityError& e) {
    throw DdsError(e.what());
  }
  if (!settings_.config_xml.empty()) {
    if (settings_.domain_id == DDS_DOMAIN_DEFAULT)
      throw DdsError("DDS: a node with its own configuration needs a domain id");
    domain_ = check(dds_create_domain(settings_.domain_id, settings_.config_xml.c_str()), "create_domain");
  }
  const dds_return_t participant = dds_create_participant(settings_.domain_id, nullptr, nullptr);
  if (participant < 0 && domain_ != 0) dds_delete(domain_);
  participant_ = check(participant, "create_participant");
}

DdsNode::~DdsNode() {
  dds_delete(participant_);  // the one teardown: children go with it
  if (domain_ != 0) dds_delete(domain_);
}

std::string DdsNode::topic_name(Topic topic) const { return topic_dds_name(topic, settings_.ros_imu_topic); }

dds_entity_t DdsNode::topic(Topic topic) {
  dds_entity_t& t = topics_[static_cast<int>(topic)];
  if (t == 0) {
    Qos qos(topic);
    const std::string name = topic_name(topic);
    t = check(dds_create_topic(participant_, descriptor(topic), name.c_str(), qos.qos, nullptr),
              "create_topic(" + name + ")");
  }
  return t;
}

bool wait_for_readers(dds_entity_t writer, std::uint32_t count, dds_duration_t timeout) {
  const auto deadline = dds_time() + timeout;
  for (;;) {
    dds_publication_matched_status_t status{};
    check(dds_get_publication_matched_status(writer, &status), "get_publication_matched_status");
    if (status.current_count >= count) return true;
    if (dds_time() >= deadline) return false;
    dds_sleepfor(DDS_MSECS(5));
  }
}

// ---------------------------------------------------------------- publisher

DdsPublisher::DdsPublisher(DdsNode& node, bool with_imu_raw, bool with_diagnostics) : node_(node) {
  if (with_diagnostics) diagnostics_ = make_writer(node, Topic::kDiagnostics);
  attitude_ = make_writer(node, Topic::kAttitude);
  ros_imu_ = make_writer(node, Topic::kRosImu);
  status_ = make_writer(node, Topic::kStatus);
  reply_ = make_writer(node, Topic::kCommandReply);
  if (with_imu_raw) imu_raw_ = make_writer(node, Topic::kImuRaw);
  Qos qos(Topic::kCommand);
  command_reader_ = check(dds_create_reader(node.participant(), node.topic(Topic::kCommand), qos.qos, nullptr),
                          "create_reader(rotahrs/command)");
}

dds_entity_t DdsPublisher::writer(Topic topic) const {
  switch (topic) {
    case Topic::kAttitude:
      return attitude_;
    case Topic::kRosImu:
      return ros_imu_;
    case Topic::kStatus:
      return status_;
    case Topic::kCommandReply:
      return reply_;
    case Topic::kImuRaw:
      return imu_raw_;
    case Topic::kDiagnostics:
      return diagnostics_;
    case Topic::kCommand:
      break;
  }
  throw DdsError("DDS: the publisher has no writer for " + node_.topic_name(topic));
}

void DdsPublisher::publish_attitude(const Snapshot& snapshot) {
  const rotahrs_dds_Attitude sample = to_dds_attitude(snapshot);
  check(dds_write(attitude_, &sample), "write(rotahrs/attitude)");
}

void DdsPublisher::publish_ros_imu(const Snapshot& snapshot) {
  const std::int64_t offset_ns = clock_ns(CLOCK_REALTIME) - clock_ns(CLOCK_MONOTONIC);
  const sensor_msgs_msg_dds__Imu_ sample = to_ros_imu(snapshot, node_.settings().imu_frame_id.c_str(), offset_ns);
  check(dds_write(ros_imu_, &sample), "write(" + node_.topic_name(Topic::kRosImu) + ")");
}

void DdsPublisher::publish_imu_raw(const rotahrs_dds_ImuRaw& sample) {
  if (imu_raw_ == 0) throw DdsError("DDS write(rotahrs/imu_raw): publisher created without the raw IMU topic");
  check(dds_write(imu_raw_, &sample), "write(rotahrs/imu_raw)");
}

void DdsPublisher::publish_status(const Snapshot& snapshot, std::uint64_t writer_generation, std::string_view detail) {
  const rotahrs_dds_Status sample = to_dds_status(snapshot, writer_generation, detail);
  check(dds_write(status_, &sample), "write(rotahrs/status)");
}

Command from_dds_command(const rotahrs_dds_Command& sample) {
  // strnlen: a sample off the wire need not be terminated within the array.
  // The kind as its bits: a value outside the C enum is undefined read as
  // that enum, and must reach validate_command to be refused.
  static_assert(sizeof sample.kind == sizeof(std::uint32_t));
  std::uint32_t kind = 0;
  std::memcpy(&kind, &sample.kind, sizeof kind);
  return Command{std::string(sample.client_id, strnlen(sample.client_id, sizeof sample.client_id)), sample.request_id,
                 static_cast<CommandKind>(kind), sample.heading_deg};
}

rotahrs_dds_CommandReply to_dds_reply(const Command& command, const CommandVerdict& verdict,
                                      rotahrs_state state_after) {
  rotahrs_dds_CommandReply sample{};
  copy_bounded(sample.client_id, command.client_id);
  sample.request_id = command.request_id;
  sample.accepted = verdict.accepted;
  copy_bounded(sample.reason, verdict.reason);
  sample.state = static_cast<rotahrs_dds_SystemState>(state_after);
  return sample;
}

void DdsPublisher::publish_diagnostics(const std::vector<DiagnosticStatus>& status) {
  if (diagnostics_ == 0) throw DdsError("DDS write(rt/diagnostics): publisher created without the diagnostics topic");
  // The sample borrows every string and holds the sequences' buffers here:
  // dds_write only reads them (as the Imu's frame_id).
  std::vector<diagnostic_msgs_msg_dds__DiagnosticStatus_> statuses(status.size());
  std::vector<std::vector<diagnostic_msgs_msg_dds__KeyValue_>> values(status.size());
  for (std::size_t i = 0; i < status.size(); ++i) {
    const DiagnosticStatus& in = status[i];
    for (const auto& [key, value] : in.values)
      values[i].push_back({const_cast<char*>(key.c_str()), const_cast<char*>(value.c_str())});
    auto& out = statuses[i];
    out.level = static_cast<std::uint8_t>(in.level);
    out.name = const_cast<char*>(in.name.c_str());
    out.message = const_cast<char*>(in.message.c_str());
    out.hardware_id = const_cast<char*>(in.hardware_id.c_str());
    out.values._maximum = out.values._length = static_cast<std::uint32_t>(values[i].size());
    out.values._buffer = values[i].data();
    out.values._release = false;
  }
  diagnostic_msgs_msg_dds__DiagnosticArray_ sample{};
  const std::int64_t stamp_ns = clock_ns(CLOCK_REALTIME);
  sample.header.stamp.sec = static_cast<std::int32_t>(stamp_ns / 1'000'000'000);
  sample.header.stamp.nanosec = static_cast<std::uint32_t>(stamp_ns % 1'000'000'000);
  sample.header.frame_id = const_cast<char*>("");
  sample.status._maximum = sample.status._length = static_cast<std::uint32_t>(statuses.size());
  sample.status._buffer = statuses.data();
  sample.status._release = false;
  check(dds_write(diagnostics_, &sample), "write(rt/diagnostics)");
}

std::optional<Command> DdsPublisher::take_command() {
  rotahrs_dds_Command sample{};
  void* samples[1] = {&sample};
  dds_sample_info_t info{};
  for (;;) {
    const dds_return_t n = check(dds_take(command_reader_, samples, &info, 1, 1), "take(rotahrs/command)");
    if (n == 0) return std::nullopt;
    if (!info.valid_data) continue;  // a disposal/unregistration notice, not a command
    return from_dds_command(sample);
  }
}

void DdsPublisher::reply(const Command& command, const CommandVerdict& verdict, rotahrs_state state_after) {
  const rotahrs_dds_CommandReply sample = to_dds_reply(command, verdict, state_after);
  check(dds_write(reply_, &sample), "write(rotahrs/command_reply)");
}

// ---------------------------------------------------------------- subscriber

DdsSubscriber::DdsSubscriber(DdsNode& node, Topic topic) : topic_(topic) {
  Qos qos(topic);
  const std::string name = node.topic_name(topic);
  reader_ =
      check(dds_create_reader(node.participant(), node.topic(topic), qos.qos, nullptr), "create_reader(" + name + ")");
  waitset_ = check(dds_create_waitset(node.participant()), "create_waitset");
  check(dds_set_status_mask(reader_, DDS_DATA_AVAILABLE_STATUS), "set_status_mask(" + name + ")");
  check(dds_waitset_attach(waitset_, reader_, reader_), "waitset_attach(" + name + ")");
}

DdsSubscriber::~DdsSubscriber() {
  // Only the waitset and reader: topics and participant belong to the node.
  dds_delete(waitset_);
  dds_delete(reader_);
}

bool DdsSubscriber::wait(dds_duration_t timeout) {
  return check(dds_waitset_wait(waitset_, nullptr, 0, timeout), "waitset_wait") > 0;
}

void DdsSubscriber::check_topic(Topic expected) const {
  if (expected != topic_) throw DdsError("DDS take: sample type does not match the subscriber's topic");
}

void DdsSubscriber::take_raw(void (*consume)(const void* sample, void* context), void* context) {
  constexpr std::size_t kBatch = 16;
  for (;;) {
    void* samples[kBatch] = {};  // null pointers: Cyclone lends its buffers
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = check(dds_take(reader_, samples, infos, kBatch, kBatch), "take");
    for (dds_return_t i = 0; i < n; ++i) {
      if (infos[i].valid_data) consume(samples[i], context);
    }
    if (n > 0) check(dds_return_loan(reader_, samples, n), "return_loan");
    if (n < static_cast<dds_return_t>(kBatch)) return;
  }
}

std::vector<RosImu> DdsSubscriber::take_ros_imu() {
  check_topic(Topic::kRosImu);
  std::vector<RosImu> out;
  take_raw(
      [](const void* sample, void* vec) {
        const auto& msg = *static_cast<const sensor_msgs_msg_dds__Imu_*>(sample);
        RosImu imu{msg, msg.header.frame_id != nullptr ? msg.header.frame_id : ""};
        imu.msg.header.frame_id = nullptr;  // the loan's string dies with the loan
        static_cast<std::vector<RosImu>*>(vec)->push_back(std::move(imu));
      },
      &out);
  return out;
}

std::vector<DiagnosticArray> DdsSubscriber::take_diagnostics() {
  check_topic(Topic::kDiagnostics);
  std::vector<DiagnosticArray> out;
  take_raw(
      [](const void* sample, void* vec) {
        const auto& msg = *static_cast<const diagnostic_msgs_msg_dds__DiagnosticArray_*>(sample);
        const auto text = [](const char* s) { return std::string(s != nullptr ? s : ""); };
        DiagnosticArray a;
        a.stamp_ns = std::int64_t{msg.header.stamp.sec} * 1'000'000'000 + msg.header.stamp.nanosec;
        a.frame_id = text(msg.header.frame_id);
        for (std::uint32_t i = 0; i < msg.status._length; ++i) {  // deep copies: the loan dies with the take
          const auto& st = msg.status._buffer[i];
          DiagnosticStatus d{
              static_cast<DiagnosticLevel>(st.level), text(st.name), text(st.message), text(st.hardware_id), {}};
          for (std::uint32_t k = 0; k < st.values._length; ++k)
            d.values.emplace_back(text(st.values._buffer[k].key), text(st.values._buffer[k].value));
          a.status.push_back(std::move(d));
        }
        static_cast<std::vector<DiagnosticArray>*>(vec)->push_back(std::move(a));
      },
      &out);
  return out;
}

// ---------------------------------------------------------------- command client

DdsCommandClient::DdsCommandClient(DdsNode& node, std::string client_id)
    : client_id_(std::move(client_id)),
      next_request_id_((std::random_device{}() | 1ULL) << 20),  // distinct across client restarts
      writer_(make_writer(node, Topic::kCommand)),
      replies_(node, Topic::kCommandReply) {
  if (client_id_.empty() || client_id_.size() > kMaxClientIdLength) {
    throw std::invalid_argument("command client id '" + client_id_ + "' must be 1.." +
                                std::to_string(kMaxClientIdLength) + " characters");
  }
}

std::uint64_t DdsCommandClient::send(CommandKind kind, double heading_deg, dds_duration_t match_timeout) {
  if (std::string_view(to_string(kind)) == "unknown") {
    throw std::invalid_argument("command kind " + std::to_string(static_cast<std::uint32_t>(kind)) + " does not exist");
  }
  if (!wait_for_readers(writer_, 1, match_timeout)) {
    throw DdsError("DDS: no rotahrs daemon is reading commands (is rotahrsd running?)");
  }
  rotahrs_dds_Command sample{};
  copy_bounded(sample.client_id, client_id_);
  sample.request_id = ++next_request_id_;
  sample.kind = static_cast<rotahrs_dds_CommandKind>(kind);
  sample.heading_deg = heading_deg;
  check(dds_write(writer_, &sample), "write(rotahrs/command)");
  return sample.request_id;
}

std::optional<CommandReply> DdsCommandClient::wait_reply(std::uint64_t request_id, dds_duration_t timeout) {
  const dds_time_t deadline = dds_time() + timeout;
  for (;;) {
    for (const auto& r : replies_.take<rotahrs_dds_CommandReply>()) {
      // Other clients' replies arrive here too: match on both ids.
      if (r.request_id == request_id && client_id_ == r.client_id) {
        return CommandReply{r.request_id, r.accepted, r.reason, static_cast<std::uint64_t>(r.state)};
      }
    }
    const dds_time_t now = dds_time();
    if (now >= deadline || !replies_.wait(deadline - now)) return std::nullopt;
  }
}

}  // namespace rotahrs::ipc
