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
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "estimator/frames.hpp"
#include "ipc/commands.hpp"
#include "ipc/snapshot.hpp"
#include "tools/commands.hpp"

namespace rotahrs::tools {
namespace {

// Exit codes beyond 0/1/2, so scripts can tell why there is no attitude.
constexpr int kExitNoWriter = 3;
constexpr int kExitStale = 4;
constexpr int kExitVersion = 5;

struct ClientArgs {
  std::string name = ROTAHRS_SHM_DEFAULT_NAME;
  bool json = false;
  double seconds = 0.0;  // watch: 0 = until Ctrl-C
  double rate_hz = 5.0;
};

const char* mode_name(std::uint64_t m) {
  return m == ROTAHRS_MODE_ROTATING ? "rotating" : m == ROTAHRS_MODE_FIXED ? "fixed" : "unknown";
}

std::string flag_names(std::uint64_t f) {
  static const std::pair<std::uint64_t, const char*> names[] = {
      {ROTAHRS_FLAG_ALIGNED, "aligned"},         {ROTAHRS_FLAG_HEADING_SET, "heading-set"},
      {ROTAHRS_FLAG_IMU_TIMEOUT, "imu-timeout"}, {ROTAHRS_FLAG_ENCODER_TIMEOUT, "encoder-timeout"},
      {ROTAHRS_FLAG_TABLE_FAULT, "table-fault"}, {ROTAHRS_FLAG_SENSOR_SATURATED, "saturated"}};
  std::string s;
  for (const auto& [bit, name] : names)
    if (f & bit) s += (s.empty() ? "" : ",") + std::string(name);
  return s.empty() ? "-" : s;
}

nlohmann::json to_json(const ipc::Snapshot& s, const ipc::WriterInfo& w, ipc::ReadResult r) {
  return {
      {"result", ipc::to_string(r)},
      {"t_ns", s.t_ns},
      {"pitch_deg", s.pitch_rad * kRadToDeg},
      {"roll_deg", s.roll_rad * kRadToDeg},
      {"heading_deg", s.heading_rad * kRadToDeg},
      {"q_d_n_wxyz", s.q_d_n},
      {"gyro_d_deg_s", {s.gyro_d_rad_s[0] * kRadToDeg, s.gyro_d_rad_s[1] * kRadToDeg, s.gyro_d_rad_s[2] * kRadToDeg}},
      {"accel_d_m_s2", s.accel_d_m_s2},
      {"sigma_deg", {s.sigma_pitch_rad * kRadToDeg, s.sigma_roll_rad * kRadToDeg, s.sigma_heading_rad * kRadToDeg}},
      {"table_deg", {s.table_az_rad * kRadToDeg, s.table_ay_rad * kRadToDeg}},
      {"state", ipc::state_name(s.state)},
      {"mode", mode_name(s.mode)},
      {"status_flags", flag_names(s.status_flags)},
      {"counters",
       {{"outputs", s.output_count},
        {"imu_samples", s.imu_samples},
        {"imu_dropped", s.imu_dropped},
        {"encoder_samples", s.encoder_samples},
        {"commands_accepted", s.commands_accepted},
        {"commands_rejected", s.commands_rejected}}},
      {"writer",
       {{"pid", w.writer_pid},
        {"generation", w.generation},
        {"heartbeat_age_ms", static_cast<double>(w.heartbeat_age_ns) * 1e-6}}}};
}

std::string human(const ipc::Snapshot& s, const ipc::WriterInfo& w) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(2);
  o << "pitch " << std::setw(7) << s.pitch_rad * kRadToDeg << "  roll " << std::setw(7) << s.roll_rad * kRadToDeg
    << "  heading " << std::setw(7) << s.heading_rad * kRadToDeg << " deg   (1-sigma " << s.sigma_pitch_rad * kRadToDeg
    << " / " << s.sigma_roll_rad * kRadToDeg << " / " << s.sigma_heading_rad * kRadToDeg << ")\n";
  o << "rate   " << std::setw(7) << s.gyro_d_rad_s[0] * kRadToDeg << " " << std::setw(7)
    << s.gyro_d_rad_s[1] * kRadToDeg << " " << std::setw(7) << s.gyro_d_rad_s[2] * kRadToDeg << " deg/s    table az "
    << std::setw(8) << s.table_az_rad * kRadToDeg << "  ay " << std::setw(8) << s.table_ay_rad * kRadToDeg << " deg\n";
  o << "state " << ipc::state_name(s.state) << ", " << mode_name(s.mode) << ", flags " << flag_names(s.status_flags)
    << "   outputs " << s.output_count << ", imu " << s.imu_samples << " (dropped " << s.imu_dropped << "), commands "
    << s.commands_accepted << "/" << s.commands_rejected << " rejected\n";
  o << "writer pid " << w.writer_pid << ", generation " << w.generation << ", heartbeat "
    << static_cast<double>(w.heartbeat_age_ns) * 1e-6 << " ms ago\n";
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

int explain(ipc::ReadResult r, const std::string& name) {
  switch (r) {
    case ipc::ReadResult::kNoWriter:
      std::cerr << "rotahrs: rotahrsd is not running (no live writer on shared-memory segment '" << name << "')\n";
      return kExitNoWriter;
    case ipc::ReadResult::kVersionMismatch:
      std::cerr << "rotahrs: segment '" << name << "' has another layout version (this rotahrs reads version "
                << ROTAHRS_SHM_LAYOUT_VERSION << "): update rotahrs or rotahrsd\n";
      return kExitVersion;
    case ipc::ReadResult::kBusy:
      std::cerr << "rotahrs: segment '" << name << "' kept changing during every read attempt\n";
      return 1;
    default:
      return 0;
  }
}

int run_get(const ClientArgs& a) {
  ipc::ReaderOptions opt;
  opt.name = a.name;
  ipc::SnapshotReader reader(opt);
  ipc::Snapshot s{};
  ipc::WriterInfo w{};
  const ipc::ReadResult r = read_once(reader, s, w);
  if (r != ipc::ReadResult::kOk && r != ipc::ReadResult::kStale) return explain(r, a.name);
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
  ipc::SnapshotReader reader(opt);
  const bool tty = isatty(STDOUT_FILENO);
  const auto period = std::chrono::duration<double>(1.0 / a.rate_hz);
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t last_outputs = 0;
  auto last_t = start;
  int lines = 0;
  while (!g_stop) {
    ipc::Snapshot s{};
    ipc::WriterInfo w{};
    const ipc::ReadResult r = read_once(reader, s, w);
    const auto now = std::chrono::steady_clock::now();
    std::ostringstream frame;
    if (r == ipc::ReadResult::kOk || r == ipc::ReadResult::kStale) {
      const double dt = std::chrono::duration<double>(now - last_t).count();
      const double rate = last_outputs && dt > 0 ? static_cast<double>(s.output_count - last_outputs) / dt : 0.0;
      last_outputs = s.output_count;
      last_t = now;
      frame << human(s, w) << "snapshot " << ipc::to_string(r) << ", " << std::fixed << std::setprecision(1) << rate
            << " outputs/s\n";
    } else {
      frame << "waiting for rotahrsd: " << ipc::to_string(r) << " (segment '" << a.name << "')\n";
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
  sub->add_flag("--json", a->json, "JSON instead of text");
  return {sub, [a] { return run_get(*a); }};
}

Command add_watch_command(CLI::App& app) {
  auto a = std::make_shared<ClientArgs>();
  auto* sub = app.add_subcommand("watch", "Live view of rotahrsd's attitude, rates, table, state and flags");
  sub->add_option("--name", a->name, "Shared-memory segment name")->capture_default_str();
  sub->add_option("--seconds", a->seconds, "Stop after this long (0: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  sub->add_option("--rate", a->rate_hz, "Refresh rate, Hz")->check(CLI::Range(0.1, 50.0))->capture_default_str();
  return {sub, [a] { return run_watch(*a); }};
}

}  // namespace rotahrs::tools
