#include "daemon/state_file.hpp"

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "storage/atomic_file.hpp"

namespace rotahrs::daemon {

std::string state_file_path(const std::string& dir) { return dir + "/rotahrsd.state.json"; }

PersistedState persisted_from(const DaemonStatus& st, const std::string& reason) {
  PersistedState p;
  p.parked = st.flags.parked;
  p.outer_z_deg = st.last.table.outer_z_rad * kRadToDeg;
  p.inner_y_deg = st.last.table.inner_y_rad * kRadToDeg;
  p.pitch_deg = st.last.pitch_deg;
  p.roll_deg = st.last.roll_deg;
  p.heading_deg = st.last.heading_deg;
  p.state = to_string(st.state);
  p.reason = reason;
  p.uptime_s = st.uptime_s;
  p.imu_rejected = st.last.counters.rejected();
  p.gaps = st.last.counters.gaps;
  p.stalls = st.counters.stalls;
  const DaemonCounters& c = st.counters;
  p.ring_overflows = c.imu_ring_overflows + c.encoder_ring_overflows + c.output_ring_overflows + c.event_ring_overflows;
  p.deadline_misses = c.imu_deadline_misses + c.motor_deadline_misses + c.estimator_deadline_misses;
  return p;
}

std::string write_state_file(const std::string& dir, const PersistedState& s) {
  const nlohmann::json j = {
      {"version", 1},
      {"parked", s.parked},
      {"table_deg", {s.outer_z_deg, s.inner_y_deg}},
      {"attitude_deg", {{"pitch", s.pitch_deg}, {"roll", s.roll_deg}, {"heading", s.heading_deg}}},
      {"state", s.state},
      {"reason", s.reason},
      {"uptime_s", s.uptime_s},
      {"imu_rejected", s.imu_rejected},
      {"gaps", s.gaps},
      {"stalls", s.stalls},
      {"ring_overflows", s.ring_overflows},
      {"deadline_misses", s.deadline_misses}};
  try {
    storage::write_file_atomically(state_file_path(dir), j.dump(2) + "\n");
  } catch (const storage::FileError& e) {
    return e.what();
  }
  return {};
}

std::string state_file_problem(const std::string& dir) {
  const std::string path = state_file_path(dir);
  std::error_code ec;
  const std::filesystem::file_status s = std::filesystem::symlink_status(path, ec);
  if (ec || !std::filesystem::exists(s) || std::filesystem::is_regular_file(s)) return {};
  return "state file " + path + " is " + (std::filesystem::is_directory(s) ? "a directory" : "not a regular file") +
         ": remove it (the daemon writes the file there at exit)";
}

std::optional<PersistedState> read_state_file(const std::string& dir) {
  if (!state_file_problem(dir).empty()) return std::nullopt;
  std::ifstream in(state_file_path(dir));
  if (!in) return std::nullopt;
  nlohmann::json j;
  try {  // a read error (EIO, or a race with a directory put there) throws from the stream
    j = nlohmann::json::parse(in, nullptr, false);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (j.is_discarded() || !j.is_object() || j.value("version", 0) != 1) return std::nullopt;
  PersistedState s;
  try {
    s.parked = j.at("parked").get<bool>();
    s.outer_z_deg = j.at("table_deg").at(0).get<double>();
    s.inner_y_deg = j.at("table_deg").at(1).get<double>();
    s.pitch_deg = j.at("attitude_deg").at("pitch").get<double>();
    s.roll_deg = j.at("attitude_deg").at("roll").get<double>();
    s.heading_deg = j.at("attitude_deg").at("heading").get<double>();
    s.state = j.at("state").get<std::string>();
    s.reason = j.at("reason").get<std::string>();
    s.uptime_s = j.at("uptime_s").get<double>();
    s.imu_rejected = j.at("imu_rejected").get<std::uint64_t>();
    s.gaps = j.at("gaps").get<std::uint64_t>();
    s.stalls = j.at("stalls").get<std::uint64_t>();
    s.ring_overflows = j.at("ring_overflows").get<std::uint64_t>();
    s.deadline_misses = j.at("deadline_misses").get<std::uint64_t>();
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
  return s;
}

}  // namespace rotahrs::daemon
