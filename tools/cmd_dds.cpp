// rotahrs dds-echo / rotahrs cmd: rotahrsd's DDS topics and commands.
// DDS picks its network from CYCLONEDDS_URI; --dds-config sets it.
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <iostream>

#include <map>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "core/frames.hpp"
#include "ipc/dds.hpp"
#include "tools/commands.hpp"

namespace rotahrs::tools {
namespace {

constexpr int kExitNoDaemon = 3;
constexpr int kExitRejected = 6;

void use_dds_config(const std::string& file) {
  if (!file.empty()) ::setenv("CYCLONEDDS_URI", ("file://" + file).c_str(), 1);
}

nlohmann::json to_json(const rotahrs_dds_Attitude& a) {
  return {{"t_ns", a.t_ns},
          {"pitch_deg", a.pitch_rad * kRadToDeg},
          {"roll_deg", a.roll_rad * kRadToDeg},
          {"heading_deg", a.heading_rad * kRadToDeg},
          {"q_d_n_wxyz", a.q_d_n},
          {"sigma_deg", {a.sigma_pitch_rad * kRadToDeg, a.sigma_roll_rad * kRadToDeg, a.sigma_heading_rad * kRadToDeg}},
          {"table_deg", {a.table_az_rad * kRadToDeg, a.table_ay_rad * kRadToDeg}},
          {"state", ipc::state_name(static_cast<std::uint64_t>(a.state))},
          {"status_flags", a.status_flags},
          {"source", ipc::source_name(static_cast<std::uint64_t>(a.source))}};
}

nlohmann::json to_json(const rotahrs_dds_Status& s) {
  return {{"t_ns", s.t_ns},
          {"generation", s.writer_generation},
          {"state", ipc::state_name(static_cast<std::uint64_t>(s.state))},
          {"mode", s.mode},
          {"calibration_state", static_cast<int>(s.calibration_state)},
          {"calibration_progress", s.calibration_progress},
          {"status_flags", s.status_flags},
          {"imu_samples", s.imu_samples},
          {"imu_dropped", s.imu_dropped},
          {"outputs", s.outputs},
          {"commands_accepted", s.commands_accepted},
          {"commands_rejected", s.commands_rejected},
          {"detail", s.detail},
          {"source", ipc::source_name(static_cast<std::uint64_t>(s.source))}};
}

nlohmann::json to_json(const rotahrs_dds_ImuRaw& s) {
  return {{"t_ns", s.t_ns},
          {"gyro_b_rad_s", s.gyro_b_rad_s},
          {"accel_b_m_s2", s.accel_b_m_s2},
          {"table_deg", {s.table_az_rad * kRadToDeg, s.table_ay_rad * kRadToDeg}}};
}

nlohmann::json to_json(const ipc::RosImu& r) {
  const auto& m = r.msg;
  return {
      {"stamp", {{"sec", m.header.stamp.sec}, {"nanosec", m.header.stamp.nanosec}}},
      {"frame_id", r.frame_id},
      {"orientation", {{"x", m.orientation.x}, {"y", m.orientation.y}, {"z", m.orientation.z}, {"w", m.orientation.w}}},
      {"angular_velocity", {m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z}},
      {"linear_acceleration", {m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z}}};
}

volatile std::sig_atomic_t g_stop = 0;

struct EchoArgs {
  std::string topic;
  long count = 0;        // 0: until Ctrl-C or the timeout
  double seconds = 0.0;  // 0: no timeout
  std::string dds_config;
  std::string ros_topic = "/rotahrs/imu";
};

int run_echo(const EchoArgs& a) {
  static const std::map<std::string, ipc::Topic> topics = {
      {"attitude", ipc::Topic::kAttitude},  {"status", ipc::Topic::kStatus},
      {"imu", ipc::Topic::kRosImu},         {"imu-raw", ipc::Topic::kImuRaw},
      {"reply", ipc::Topic::kCommandReply}, {"diagnostics", ipc::Topic::kDiagnostics}};
  const auto it = topics.find(a.topic);
  if (it == topics.end()) {
    std::cerr << "rotahrs dds-echo: unknown topic '" << a.topic
              << "' (attitude, status, imu, imu-raw, reply, diagnostics)\n";
    return kExitBadInput;
  }
  use_dds_config(a.dds_config);
  std::signal(SIGINT, [](int) { g_stop = 1; });
  ipc::DdsSettings settings;
  settings.ros_imu_topic = a.ros_topic;
  ipc::DdsNode node(settings);
  ipc::DdsSubscriber sub(node, it->second);
  std::cerr << "rotahrs dds-echo: listening on '" << node.topic_name(it->second) << "'\n";
  long seen = 0;
  const double deadline_s = a.seconds > 0 ? a.seconds : 1e18;
  double waited_s = 0.0;
  auto print = [&](const nlohmann::json& j) {
    std::cout << j.dump() << "\n";
    ++seen;
  };
  while (!g_stop && waited_s < deadline_s && (a.count == 0 || seen < a.count)) {
    if (!sub.wait(DDS_MSECS(100))) {
      waited_s += 0.1;
      continue;
    }
    switch (it->second) {
      case ipc::Topic::kAttitude:
        for (const auto& s : sub.take<rotahrs_dds_Attitude>()) print(to_json(s));
        break;
      case ipc::Topic::kStatus:
        for (const auto& s : sub.take<rotahrs_dds_Status>()) print(to_json(s));
        break;
      case ipc::Topic::kImuRaw:
        for (const auto& s : sub.take<rotahrs_dds_ImuRaw>()) print(to_json(s));
        break;
      case ipc::Topic::kRosImu:
        for (const auto& s : sub.take_ros_imu()) print(to_json(s));
        break;
      case ipc::Topic::kCommandReply:
        for (const auto& s : sub.take<rotahrs_dds_CommandReply>())
          print({{"client_id", s.client_id},
                 {"request_id", s.request_id},
                 {"accepted", s.accepted},
                 {"reason", s.reason}});
        break;
      case ipc::Topic::kDiagnostics:
        for (const auto& array : sub.take_diagnostics()) {
          nlohmann::json status = nlohmann::json::array();
          for (const auto& d : array.status) {
            nlohmann::json values = nlohmann::json::object();
            for (const auto& [key, value] : d.values) values[key] = value;
            status.push_back(
                {{"level", ipc::to_string(d.level)}, {"name", d.name}, {"message", d.message}, {"values", values}});
          }
          print({{"stamp_ns", array.stamp_ns}, {"status", status}});
        }
        break;
      case ipc::Topic::kCommand:
        break;
    }
    std::cout.flush();
  }
  if (seen == 0) {
    std::cerr << "rotahrs dds-echo: nothing received on '" << node.topic_name(it->second)
              << "' (is rotahrsd running?)\n";
    return kExitNoDaemon;
  }
  return 0;
}

struct CmdArgs {
  std::string verb;
  std::optional<std::string> heading;  // as typed; parsed by parse_heading_deg
  double timeout_s = 5.0;
  std::string dds_config;
  std::string client_id;  // "" = rotahrs-cli-<pid>
};

// The whole argument as a finite number of degrees, or nothing: CLI11 took
// '' for 0 and let "nan" through.
std::optional<double> parse_heading_deg(const std::string& text) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;  // from_chars takes '-' only
  double deg = 0.0;
  const auto [end, ec] = std::from_chars(first, last, deg);
  if (ec != std::errc{} || end != last || first == last || !std::isfinite(deg)) return std::nullopt;
  return deg;
}

int run_cmd(const CmdArgs& a) {
  static const std::map<std::string, ipc::CommandKind> verbs = {{"set-heading", ipc::CommandKind::kSetHeading},
                                                                {"calibrate", ipc::CommandKind::kStartCalibration},
                                                                {"park", ipc::CommandKind::kPark},
                                                                {"resume", ipc::CommandKind::kResume},
                                                                {"gyrocompass", ipc::CommandKind::kGyrocompass}};
  const auto it = verbs.find(a.verb);
  if (it == verbs.end()) {
    std::cerr << "rotahrs cmd: unknown command '" << a.verb
              << "' (set-heading DEG, calibrate, park, resume, gyrocompass)\n";
    return kExitBadInput;
  }
  const bool needs_heading = it->second == ipc::CommandKind::kSetHeading;
  std::optional<double> heading_deg;
  if (needs_heading && !a.heading) {
    std::cerr << "rotahrs cmd: set-heading needs a heading in degrees, e.g. 'rotahrs cmd set-heading 90'\n";
    return kExitBadInput;
  }
  if (needs_heading && !(heading_deg = parse_heading_deg(*a.heading))) {
    std::cerr << "rotahrs cmd: set-heading: '" << *a.heading
              << "' is not a heading in degrees (a finite number, e.g. 'rotahrs cmd set-heading 90')\n";
    return kExitBadInput;
  }
  if (!needs_heading && a.heading) {
    std::cerr << "rotahrs cmd: " << a.verb << " takes no argument (got '" << *a.heading << "')\n";
    return kExitBadInput;
  }
  use_dds_config(a.dds_config);
  ipc::DdsNode node;
  ipc::DdsCommandClient client(node, a.client_id.empty() ? "rotahrs-cli-" + std::to_string(::getpid()) : a.client_id);
  const auto timeout = static_cast<dds_duration_t>(a.timeout_s * 1e9);
  std::uint64_t id = 0;
  try {
    id = client.send(it->second, heading_deg.value_or(0.0), timeout);
  } catch (const ipc::DdsError& e) {
    std::cerr << "rotahrs cmd: " << e.what() << "\n";
    return kExitNoDaemon;
  }
  const std::optional<ipc::CommandReply> reply = client.wait_reply(id, timeout);
  if (!reply) {
    std::cerr << "rotahrs cmd: no reply from rotahrsd within " << a.timeout_s << " s\n";
    return kExitNoDaemon;
  }
  if (!reply->accepted) {
    std::cerr << "rotahrs cmd: " << a.verb << " rejected: " << reply->reason << "\n";
    return kExitRejected;
  }
  std::cout << a.verb << ": accepted; daemon now " << ipc::state_name(reply->state_after) << "\n";
  return 0;
}

}  // namespace

Command add_dds_echo_command(CLI::App& app) {
  auto a = std::make_shared<EchoArgs>();
  auto* sub = app.add_subcommand("dds-echo", "Print rotahrsd's DDS samples as JSON lines");
  sub->add_option("topic", a->topic,
                  "attitude, status, imu (ROS 2 sensor_msgs/Imu), imu-raw, reply, diagnostics (ROS 2 /diagnostics)")
      ->required();
  sub->add_option("--count,-n", a->count, "Stop after this many samples")->check(CLI::NonNegativeNumber);
  sub->add_option("--seconds", a->seconds, "Stop after this long")->check(CLI::NonNegativeNumber);
  sub->add_option("--ros-topic", a->ros_topic, "ROS 2 name of the Imu topic")->capture_default_str();
  sub->add_option("--dds-config", a->dds_config, "Cyclone DDS XML config (sets CYCLONEDDS_URI)");
  return {sub, [a] { return run_echo(*a); }};
}

Command add_cmd_command(CLI::App& app) {
  auto a = std::make_shared<CmdArgs>();
  auto* sub =
      app.add_subcommand("cmd", "Send rotahrsd a command: set-heading DEG, calibrate, park, resume, gyrocompass");
  sub->add_option("command", a->verb, "set-heading, calibrate, park, resume or gyrocompass")->required();
  sub->add_option("heading_deg", a->heading, "set-heading: compass heading, deg");
  sub->add_option("--timeout", a->timeout_s, "Wait this long for the daemon, s")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--dds-config", a->dds_config, "Cyclone DDS XML config (sets CYCLONEDDS_URI)");
  sub->add_option("--client-id", a->client_id,
                  "Command client id (rotahrsd's outputs.command_clients); "
                  "default rotahrs-cli-<pid>");
  return {sub, [a] { return run_cmd(*a); }};
}

}  // namespace rotahrs::tools
