// rotahrs get / rotahrs watch: the daemon's latest attitude from the
// shared-memory snapshot (no DDS, no daemon round trip).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/frames.hpp"
#include "ipc/snapshot.hpp"
#include "ipc/snapshot_enums.hpp"
#include "tools/commands.hpp"

namespace rotahrs::tools {
namespace {

// Exit codes beyond 0/1/2, so scripts can tell why there is no attitude.
constexpr int kExitNoWriter = 3;
constexpr int kExitStale = 4;
constexpr int kExitVersion = 5;
constexpr int kExitPermission = 7;

struct ClientArgs {
  std::string name = ROTAHRS_SHM_DEFAULT_NAME;
  std::string owner = ROTAHRS_SHM_DEFAULT_OWNER;  // besides this user, who may own the segment
  bool json = false;
  double seconds = 0.0;  // watch: 0 = until Ctrl-C
  double rate_hz = 5.0;
};

// "scheme step 5/16, turning 42 %, cycle 3" or "moving 42 %" or "holding".
std::string table_activity(const ipc::Snapshot& s) {
  std::ostringstream o;
  o << ipc::table_activity_name(s.table_activity);
  if (s.table_activity == ROTAHRS_TABLE_SCHEME) {
    o << " step " << s.scheme_step + 1 << "/" << s.scheme_steps << ", "
      << (s.step_phase < 1.0 ? "turning " + std::to_string(std::lround(s.step_phase * 100.0)) + " %"
                             : std::string("dwelling"))
      << ", cycle " << s.scheme_cycles + 1;
  } else if (s.table_activity == ROTAHRS_TABLE_MOVING) {
    o << " " << std::lround(s.step_phase * 100.0) << " %";
  }
  return o.str();
}

nlohmann::json to_json(const ipc::Snapshot& s, const ipc::WriterInfo& w, ipc::ReadResult r) {
  return {
      {"result", ipc::to_string(r)},
      {"source", ipc::source_name(s.source)},
      {"t_ns", s.t_ns},
      {"pitch_deg", s.pitch_rad * kRadToDeg},
      {"roll_deg", s.roll_rad * kRadToDeg},
      {"heading_deg", s.heading_rad * kRadToDeg},
      {"heading_known", (s.status_flags & ROTAHRS_FLAG_HEADING_UNKNOWN) == 0},
      {"q_d_n_wxyz", s.q_d_n},
      {"w_nd_d_deg_s", {s.w_nd_d_rad_s[0] * kRadToDeg, s.w_nd_d_rad_s[1] * kRadToDeg, s.w_nd_d_rad_s[2] * kRadToDeg}},
      {"accel_d_m_s2", s.accel_d_m_s2},
      {"sigma_deg", {s.sigma_pitch_rad * kRadToDeg, s.sigma_roll_rad * kRadToDeg, s.sigma_heading_rad * kRadToDeg}},
      {"table_deg", {s.table_az_rad * kRadToDeg, s.table_ay_rad * kRadToDeg}},
      {"table",
       {{"activity", ipc::table_activity_name(s.table_activity)},
        {"scheme_step", s.scheme_step},
        {"scheme_steps", s.scheme_steps},
        {"scheme_cycles", s.scheme_cycles},
        {"step_phase", s.step_phase}}},
      {"calibration_progress", s.calibration_progress},
      {"state", ipc::state_name(s.state)},
      {"mode", ipc::mode_name(s.mode)},
      {"status_flags", ipc::flag_names(s.status_flags)},
      {"counters",
       {{"outputs", s.output_count},
        {"imu_samples", s.imu_samples},
        {"imu_dropped", s.imu_dropped},
        {"encoder_samples", s.encoder_samples},
        {"commands_accepted", s.commands_accepted},
        {"commands_rejected", s.commands_rejected},
        {"dds_attitude_samples", s.dds_attitude_samples},
        {"dds_ros_imu_samples", s.dds_ros_imu_samples},
        {"dds_status_samples", s.dds_status_samples},
        {"dds_imu_raw_samples", s.dds_imu_raw_samples}}},
      {"writer",
       {{"pid", w.writer_pid},
        {"generation", w.generation},
        {"heartbeat_age_ms", static_cast<double>(w.heartbeat_age_ns) * 1e-6}}}};
}

std::string human(const ipc::Snapshot& s, const ipc::WriterInfo& w) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(2);
  // First, so nobody takes a simulated or replayed attitude for the vehicle's.
  if (s.source != ROTAHRS_SOURCE_HARDWARE)
    o << "SOURCE " << ipc::source_name(s.source) << ": not the vehicle's attitude\n";
  o << "pitch " << std::setw(7) << s.pitch_rad * kRadToDeg << "  roll " << std::setw(7) << s.roll_rad * kRadToDeg
    << "  heading " << std::setw(7) << s.heading_rad * kRadToDeg << " deg   (1-sigma " << s.sigma_pitch_rad * kRadToDeg
    << " / " << s.sigma_roll_rad * kRadToDeg << " / " << s.sigma_heading_rad * kRadToDeg << ")\n";
  if (s.status_flags & ROTAHRS_FLAG_GYROCOMPASS) {
    if (s.status_flags & ROTAHRS_FLAG_HEADING_UNKNOWN)
      o << "gyrocompassing: no north yet (it comes with the first whole table cycle)\n";
    else
      o << "gyrocompassing: the heading is the north found so far (1-sigma above); aligning goes on\n";
  } else if (s.status_flags & ROTAHRS_FLAG_HEADING_UNKNOWN) {
    o << "heading unknown: no heading reference (rotahrs cmd set-heading); heading is relative to the start\n";
  }
  o << "rate   " << std::setw(7) << s.w_nd_d_rad_s[0] * kRadToDeg << " " << std::setw(7)
    << s.w_nd_d_rad_s[1] * kRadToDeg << " " << std::setw(7) << s.w_nd_d_rad_s[2] * kRadToDeg << " deg/s    table az "
    << std::setw(8) << s.table_az_rad * kRadToDeg << "  ay " << std::setw(8) << s.table_ay_rad * kRadToDeg << " deg\n";
  o << "table " << table_activity(s);
  if (s.calibration_state == ROTAHRS_CAL_RUNNING)
    o << "   calibration " << std::lround(s.calibration_progress * 100.0) << " %";
  o << "\n";
  o << "source " << ipc::source_name(s.source) << ", state " << ipc::state_name(s.state) << ", "
    << ipc::mode_name(s.mode) << ", flags " << ipc::flag_names(s.status_flags) << "   outputs " << s.output_count
    << ", imu " << s.imu_samples << " (dropped " << s.imu_dropped << "), commands " << s.commands_accepted << "/"
    << s.commands_rejected << " rejected\n";
  o << "writer pid " << w.writer_pid << ", generation " << w.generation << ", heartbeat "
    << static_cast<double>(w.heartbeat_age_ns) * 1e-6 << " ms ago\n";
  return o.str();
}

// Per second between two copies: the snapshot itself, IMU samples and each DDS topic.
std::string topic_rates(const ipc::Snapshot& a, const ipc::Snapshot& b, double dt_s) {
  const auto rate = [&](std::uint64_t before, std::uint64_t after) {
    return dt_s > 0.0 && after >= before ? static_cast<double>(after - before) / dt_s : 0.0;
  };
  std::ostringstream o;
  o << std::fixed << std::setprecision(1) << "snapshot " << rate(a.output_count, b.output_count) << ", imu "
    << rate(a.imu_samples, b.imu_samples) << ", dds attitude " << rate(a.dds_attitude_samples, b.dds_attitude_samples)
    << ", ros imu " << rate(a.dds_ros_imu_samples, b.dds_ros_imu_samples) << ", status "
    << rate(a.dds_status_samples, b.dds_status_samples) << ", imu_raw "
    << rate(a.dds_imu_raw_samples, b.dds_imu_raw_samples);
  return o.str();
}

// Reads until ok/stale or a definite answer; a busy reader retries briefly.
ipc::ReadResult read_once(ipc::SnapshotReader& reader, ipc::Snapshot& s, ipc::WriterInfo& w) {
  ipc::ReadResult r = ipc::ReadResult::kBusy;
  for (int i = 0; i < 10 && r == ipc::ReadResult::kBusy; ++i) {
    r = reader.read(s, &w);
    if (r == ipc::ReadResult::kBusy) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return r;
}

int explain(ipc::ReadResult r, const std::string& name, const ipc::WriterInfo& w, const std::string& reason) {
  switch (r) {
    case ipc::ReadResult::kNoWriter:
      std::cerr << "rotahrs: rotahrsd is not running (no live writer on shared-memory segment '" << name
                << "': " << reason << ")\n";
      return kExitNoWriter;
    case ipc::ReadResult::kVersionMismatch:
      if (w.layout_version == 0)
        std::cerr << "rotahrs: segment '" << name << "' is not a rotahrs snapshot: " << reason << "\n";
      else
        std::cerr << "rotahrs: segment '" << name << "' has layout version " << w.layout_version
                  << "; this rotahrs reads version " << ROTAHRS_SHM_LAYOUT_VERSION << ": update rotahrs or rotahrsd\n";
      return kExitVersion;
    case ipc::ReadResult::kPermissionDenied:
      std::cerr << "rotahrs: " << reason
                << ": run as rotahrsd's user or a member of the segment's group (rotahrsd: outputs.shm_group)\n";
      return kExitPermission;
    case ipc::ReadResult::kBusy:
      std::cerr << "rotahrs: " << reason << "\n";
      return 1;
    default:
      return 0;
  }
}

int run_get(const ClientArgs& a) {
  ipc::ReaderOptions opt;
  opt.name = a.name;
  opt.trusted_owner = a.owner;
  ipc::SnapshotReader reader(opt);
  ipc::Snapshot s{};
  ipc::WriterInfo w{};
  const ipc::ReadResult r = read_once(reader, s, w);
  if (r != ipc::ReadResult::kOk && r != ipc::ReadResult::kStale) return explain(r, a.name, w, reader.reason());
  if (a.json) {
    std::cout << to_json(s, w, r).dump(2) << "\n";
  } else {
    std::cout << human(s, w);
  }
  if (r == ipc::ReadResult::kStale) {
    std::cerr << "rotahrs: warning: the snapshot is stale (heartbeat " << static_cast<double>(w.heartbeat_age_ns) * 1e-6
              << " ms ago): rotahrsd is alive but not publishing\n";
    return kExitStale;
  }
  return 0;
}

volatile std::sig_atomic_t g_stop = 0;

int run_watch(const ClientArgs& a) {
  std::signal(SIGINT, [](int) { g_stop = 1; });
  ipc::ReaderOptions opt;
  opt.name = a.name;
  opt.trusted_owner = a.owner;
  ipc::SnapshotReader reader(opt);
  const bool tty = isatty(STDOUT_FILENO);
  const auto period = std::chrono::duration<double>(1.0 / a.rate_hz);
  const auto start = std::chrono::steady_clock::now();
  std::optional<std::pair<ipc::Snapshot, std::uint64_t>> last;  // previous copy and its writer generation
  auto last_t = start;
  int lines = 0;
  while (!g_stop) {
    ipc::Snapshot s{};
    ipc::WriterInfo w{};
    const ipc::ReadResult r = read_once(reader, s, w);
    const auto now = std::chrono::steady_clock::now();
    std::ostringstream frame;
    if (r == ipc::ReadResult::kOk || r == ipc::ReadResult::kStale) {
      frame << human(s, w) << "snapshot " << ipc::to_string(r) << "; rates /s: ";
      // Counters restart with a new writer: rates only between copies of one generation.
      if (last && last->second == w.generation) {
        frame << topic_rates(last->first, s, std::chrono::duration<double>(now - last_t).count()) << "\n";
      } else {
        frame << "(measuring)\n";
      }
      last.emplace(s, w.generation);
      last_t = now;
    } else {
      // Waiting cannot mend these: say why and stop.
      if (r == ipc::ReadResult::kVersionMismatch || r == ipc::ReadResult::kPermissionDenied)
        return explain(r, a.name, w, reader.reason());
      frame << "waiting for rotahrsd: " << ipc::to_string(r) << " (" << reader.reason() << ")\n";
    }
    const std::string text = frame.str();
    // Redraw in place on a terminal; plain lines into a pipe or file.
    if (tty && lines > 0) std::cout << "\033[" << lines << "A\033[J";
    std::cout << text << std::flush;
    lines = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    if (a.seconds > 0 && std::chrono::duration<double>(now - start).count() >= a.seconds) break;
    std::this_thread::sleep_for(period);
  }
  return 0;
}

}  // namespace

Command add_get_command(CLI::App& app) {
  auto a = std::make_shared<ClientArgs>();
  auto* sub = app.add_subcommand("get", "One attitude snapshot from the running rotahrsd (shared memory)");
  sub->add_option("--name", a->name, "Shared-memory segment name")->capture_default_str();
  sub->add_option("--shm-owner", a->owner, "rotahrsd's user: a segment of anyone else (but you) is refused")
      ->capture_default_str();
  sub->add_flag("--json", a->json, "JSON instead of text");
  return {sub, [a] { return run_get(*a); }};
}

Command add_watch_command(CLI::App& app) {
  auto a = std::make_shared<ClientArgs>();
  auto* sub = app.add_subcommand("watch", "Live view of rotahrsd's attitude, rates, table, state and flags");
  sub->add_option("--name", a->name, "Shared-memory segment name")->capture_default_str();
  sub->add_option("--shm-owner", a->owner, "rotahrsd's user: a segment of anyone else (but you) is refused")
      ->capture_default_str();
  sub->add_option("--seconds", a->seconds, "Stop after this long (0: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  sub->add_option("--rate", a->rate_hz, "Refresh rate, Hz")->check(CLI::Range(0.1, 50.0))->capture_default_str();
  return {sub, [a] { return run_watch(*a); }};
}

}  // namespace rotahrs::tools
