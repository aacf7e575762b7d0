// rotahrs replay LOG: the daemon's record log through the same estimator
// passes offline, as fast as the CPU allows; every estimate compared bit for
// bit with the live one. Exit 0 only if all matched and nothing was skipped.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "daemon/config.hpp"
#include "record/log_writer.hpp"
#include "record/replay.hpp"
#include "sim/report.hpp"
#include "tools/commands.hpp"

namespace rotahrs::tools {
namespace {

namespace fs = std::filesystem;
constexpr int kExitMismatch = 1;  // replay differs from live, or the log had corrupt/lost records

struct ReplayArgs {
  std::string log, config, out_dir;
  bool json = false, no_plot = false;
};

// Attitude over time, like `rotahrs sim`'s figure (one panel per angle).
std::string write_replay_plot(const fs::path& dir, const fs::path& csv) {
  const fs::path gp = dir / "replay.gp";
  std::ofstream g(gp);
  if (!g) return "cannot write " + gp.string();
  g << "set terminal pngcairo size 1000,900 font ',10'\nset output '" << (dir / "replay.png").string() << "'\n"
    << "set datafile separator ','\nset key outside right top\nset grid\nset multiplot layout 3,1 title 'replay'\n";
  const char* names[3] = {"pitch", "roll", "heading"};
  for (int a = 0; a < 3; ++a) {
    g << "set ylabel '" << names[a] << " (deg)'\n" << (a == 2 ? "set xlabel 'time (s)'\n" : "");
    g << "plot '" << csv.string() << "' every ::1 using 1:" << 2 + a
      << " with lines lw 1.5 title 'replayed', '' every ::1 using 1:" << 5 + a << " with lines dt 2 title 'live'\n";
  }
  g << "unset multiplot\n";
  g.close();
  return sim::run_gnuplot(gp);
}

nlohmann::json output_json(const NavOutput& o) {
  return {{"t_ns", o.t_ns},
          {"pitch_deg", o.pitch_deg},
          {"roll_deg", o.roll_deg},
          {"heading_deg", o.heading_deg},
          {"state", to_string(o.state)}};
}

int run_replay(const ReplayArgs& a) {
  std::optional<NavigatorSettings> settings;
  if (!a.config.empty()) settings = daemon::navigator_settings(daemon::load_config(a.config));  // ConfigError: exit 2
  std::vector<fs::path> files;
  if (a.log.ends_with(".rlog"))
    files.emplace_back(a.log);
  else
    files = record::log_files(a.log);
  if (files.empty()) {
    std::cerr << "rotahrs replay: no record log " << a.log << ".000000.rlog (nor a .rlog file)\n";
    return kExitBadInput;
  }
  const fs::path out = a.out_dir;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << "rotahrs replay: cannot create " << out << ": " << ec.message() << "\n";
    return kExitBadInput;
  }
  const fs::path csv = out / "replay.csv";
  std::ofstream c(csv);
  if (!c) {
    std::cerr << "rotahrs replay: cannot write " << csv << "\n";
    return kExitBadInput;
  }
  c.precision(17);
  c << "t_s,pitch_deg,roll_deg,heading_deg,live_pitch_deg,live_roll_deg,live_heading_deg,identical\n";
  std::int64_t t0 = -1;
  record::LogReader reader(files);
  const auto start = std::chrono::steady_clock::now();
  record::ReplayResult r;
  try {
    r = record::replay_log(reader, settings, [&](const NavOutput& o, const NavOutput* live) {
      if (t0 < 0) t0 = o.t_ns;
      c << static_cast<double>(o.t_ns - t0) * 1e-9 << ',' << o.pitch_deg << ',' << o.roll_deg << ',' << o.heading_deg
        << ',';
      if (live)
        c << live->pitch_deg << ',' << live->roll_deg << ',' << live->heading_deg << ','
          << (record::bitwise_equal(record::Record(*live), record::Record(o)) ? 1 : 0) << '\n';
      else
        c << ",,,0\n";
    });
  } catch (const record::LogError& e) {
    std::cerr << "rotahrs replay: " << e.what() << "\n";
    return kExitBadInput;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  c.close();
  const double span_s = static_cast<double>(r.last_t_ns - r.first_t_ns) * 1e-9;
  const std::string plot = a.no_plot ? "" : write_replay_plot(out, csv);

  for (const record::LogIssue& i : r.issues)
    std::cerr << "rotahrs replay: " << i.describe() << " (skipped to the next valid record)\n";
  if (r.recorder_losses > 0)
    std::cerr << "rotahrs replay: the live recorder dropped records " << r.recorder_losses
              << " time(s): the log is incomplete\n";
  nlohmann::json j = {{"files", files.size()},
                      {"records", r.records},
                      {"imu_samples", r.imu_samples},
                      {"encoder_samples", r.encoder_samples},
                      {"steps", r.steps},
                      {"live_outputs", r.live_outputs},
                      {"replayed_outputs", r.replayed_outputs},
                      {"compared", r.compared},
                      {"identical", r.identical},
                      {"mismatches", r.mismatches},
                      {"corrupt_spans", r.issue_count},
                      {"recorder_losses", r.recorder_losses},
                      {"settings", r.settings_from_log ? "log" : "--config"},
                      {"log_span_s", span_s},
                      {"wall_s", wall_s},
                      {"speed_up", wall_s > 0 ? span_s / wall_s : 0.0},
                      {"csv", csv.string()},
                      {"clean", r.clean()}};
  if (r.first_mismatch)
    j["first_mismatch"] = {{"index", r.first_mismatch->index},
                           {"live", output_json(r.first_mismatch->live)},
                           {"replayed", output_json(r.first_mismatch->replayed)}};
  if (!plot.empty()) j["plot_note"] = "no figure: " + plot;
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "replayed " << r.records << " records (" << r.imu_samples << " IMU, " << r.encoder_samples
              << " encoder, " << r.steps << " passes) from " << files.size() << " file(s), " << span_s
              << " s of log in " << wall_s << " s (" << (wall_s > 0 ? span_s / wall_s : 0.0) << "x)\n"
              << "estimates: " << r.identical << " of " << r.live_outputs << " live bit-identical, " << r.mismatches
              << " differ, " << r.replayed_outputs << " replayed; corrupt spans " << r.issue_count << "\n"
              << "wrote " << csv.string() << (plot.empty() && !a.no_plot ? ", " + (out / "replay.png").string() : "")
              << "\n";
    if (r.first_mismatch)
      std::cout << "first mismatch: estimate " << r.first_mismatch->index << " at t_ns " << r.first_mismatch->live.t_ns
                << "\n";
  }
  return r.clean() ? 0 : kExitMismatch;
}

}  // namespace

Command add_replay_command(CLI::App& app) {
  auto a = std::make_shared<ReplayArgs>();
  a->out_dir = "rotahrs-out/replay";
  CLI::App* sub =
      app.add_subcommand("replay", "Run the estimator on a rotahrsd record log; compare with the live estimates");
  sub->add_option("log", a->log, "Log prefix (<prefix>.NNNNNN.rlog) or one .rlog file")->required();
  sub->add_option("--config", a->config,
                  "rotahrsd config to take the navigator settings from (default: the log's own)");
  sub->add_option("--out", a->out_dir, "Output folder (replay.csv, replay.png)")->capture_default_str();
  sub->add_flag("--json", a->json, "Print JSON instead of the summary");
  sub->add_flag("--no-plot", a->no_plot, "Do not run gnuplot");
  return {sub, [a] { return run_replay(*a); }};
}

}  // namespace rotahrs::tools
