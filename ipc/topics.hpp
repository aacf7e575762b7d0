#pragma once
// The rotahrs DDS topics as one list: the participant creates them from it
// (ipc/dds.cpp) and DDS Security grants them from it (ipc/security.cpp, the
// permissions per role), so no topic is created that a role cannot be
// granted, or granted that is never created. Header-only: the security
// tooling does not link the DDS participant.
#include <array>
#include <cctype>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace rotahrs::ipc {

enum class Topic { kAttitude, kImuRaw, kStatus, kCommand, kCommandReply, kRosImu, kDiagnostics };

// Who writes a topic: the daemon (its outputs, its replies) or a commanding client.
enum class TopicWriter { kDaemonOutput, kDaemonReply, kCommander };

struct TopicSpec {
  Topic topic;
  const char* dds_name;  // nullptr: the configured ROS 2 Imu topic (DdsSettings::ros_imu_topic)
  TopicWriter writer;
};

inline constexpr std::array<TopicSpec, 7> kTopics{{
    {Topic::kAttitude, "rotahrs/attitude", TopicWriter::kDaemonOutput},
    {Topic::kImuRaw, "rotahrs/imu_raw", TopicWriter::kDaemonOutput},
    {Topic::kStatus, "rotahrs/status", TopicWriter::kDaemonOutput},
    {Topic::kCommand, "rotahrs/command", TopicWriter::kCommander},
    {Topic::kCommandReply, "rotahrs/command_reply", TopicWriter::kDaemonReply},
    {Topic::kRosImu, nullptr, TopicWriter::kDaemonOutput},
    {Topic::kDiagnostics, "rt/diagnostics", TopicWriter::kDaemonOutput},  // ROS 2 /diagnostics
}};

constexpr bool topics_in_enum_order() {
  for (std::size_t i = 0; i < kTopics.size(); ++i)
    if (static_cast<std::size_t>(kTopics[i].topic) != i) return false;
  return true;
}
static_assert(topics_in_enum_order(), "kTopics is indexed by Topic");

// "/a/b" -> "rt/a/b", the rmw_cyclonedds mapping. Throws std::invalid_argument
// naming the problem for anything ROS 2 would not accept as a topic name.
inline std::string ros_topic_to_dds(std::string_view ros_name) {
  const auto bad = [&](const char* why) {
    return std::invalid_argument("ROS topic name '" + std::string(ros_name) + "': " + why);
  };
  if (ros_name.size() < 2 || ros_name.front() != '/') throw bad("must be absolute, e.g. /rotahrs/imu");
  if (ros_name.back() == '/') throw bad("must not end with '/'");
  if (ros_name.find("//") != std::string_view::npos) throw bad("must not contain '//'");
  for (const char c : ros_name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/')) {
      throw bad("only letters, digits, '_' and '/' are allowed");
    }
  }
  return "rt" + std::string(ros_name);
}

// A topic's name on the wire; the ROS Imu's from its ROS 2 name.
inline std::string topic_dds_name(Topic topic, std::string_view ros_imu_topic) {
  const TopicSpec& spec = kTopics[static_cast<std::size_t>(topic)];
  return spec.dds_name != nullptr ? std::string(spec.dds_name) : ros_topic_to_dds(ros_imu_topic);
}

}  // namespace rotahrs::ipc
