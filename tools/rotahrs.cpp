// rotahrs: the command-line tool. Simulation studies and scheme checks now;
// calibration, replay and the live client join as their issues land.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>

#include "motor/scheme_analysis.hpp"
#include "sim/report.hpp"
#include "sim/scenario.hpp"
#include "sim/study.hpp"

namespace fs = std::filesystem;
using namespace rotahrs;

namespace {

constexpr int kExitBadInput = 2;

struct SimArgs {
  std::vector<std::string> scenarios;
  std::vector<std::string> overrides;
  std::string scenario_dir;
  std::string out_dir = "rotahrs-out";
  int runs = 0;
  long long seed = -1;
  int jobs = 0;
  bool json = false;
  bool no_plot = false;
  bool quiet = false;
};

std::vector<std::string> with_cli_overrides(const SimArgs& a) {
  std::vector<std::string> o = a.overrides;
  if (a.runs > 0) o.push_back("run.runs=" + std::to_string(a.runs));
  if (a.seed >= 0) o.push_back("run.seed=" + std::to_string(a.seed));
  return o;
}

int cmd_sim(const SimArgs& a) {
  const std::string dir = a.scenario_dir.empty() ? sim::default_scenario_dir() : a.scenario_dir;
  // Load every scenario first so that a typo in the last one fails before
  // minutes of work on the first.
  std::vector<sim::Scenario> scenarios;
  for (const auto& name : a.scenarios) scenarios.push_back(sim::load_scenario(name, dir, with_cli_overrides(a)));

  const bool tty = isatty(STDERR_FILENO) && !a.quiet;
  nlohmann::json all = nlohmann::json::array();
  for (const auto& sc : scenarios) {
    sim::RunOptions opt;
    opt.jobs = a.jobs;
    if (tty) {
      opt.progress = [&](sim::TableMode m, int done, int total) {
        std::cerr << "\r  " << sc.name << " " << sim::to_string(m) << ": " << done << "/" << total << " runs" << std::flush;
        if (done == total) std::cerr << "\r\033[K" << std::flush;
      };
    }
    const sim::StudyResult r = sim::run_study(sc, opt);

    const fs::path out = fs::path(a.out_dir) / sc.name;
    fs::create_directories(out);
    const fs::path csv = out / (sc.name + ".csv");
    sim::write_csv(csv, r);
    const nlohmann::json j = sim::to_json(r);
    std::ofstream(out / (sc.name + ".json")) << j.dump(2) << "\n";
    std::string plot_note;
    if (!a.no_plot) {
      const std::string why = sim::write_plot(out, r, csv);
      plot_note = why.empty() ? (out / (sc.name + ".png")).string() : "no figure: " + why;
    }
    if (a.json) {
      all.push_back(j);
    } else {
      sim::print_table(std::cout, r);
      std::cout << "  written: " << csv.string() << ", " << (out / (sc.name + ".json")).string();
      if (!plot_note.empty()) std::cout << ", " << plot_note;
      std::cout << "\n\n";
    }
  }
  if (a.json) std::cout << (all.size() == 1 ? all[0] : all).dump(2) << "\n";
  return 0;
}

struct SchemeArgs {
  std::string scenario = "paper-constant";
  std::string scenario_dir;
  std::vector<std::string> overrides;
};

int cmd_scheme_check(const SchemeArgs& a) {
  const std::string dir = a.scenario_dir.empty() ? sim::default_scenario_dir() : a.scenario_dir;
  const sim::Scenario sc = sim::load_scenario(a.scenario, dir, a.overrides);
  const motor::SchemeAnalysis an = motor::analyse_scheme(sc.scheme);
  std::cout << std::fixed;
  std::cout << "scheme of " << sc.name << ": " << sc.scheme.steps.size() << " steps, cycle " << std::setprecision(1)
            << an.cycle_s << " s\n";
  std::cout << "integral of C_b_n over one cycle (s), static vehicle, C_b_r = I; max |element| = " << std::scientific
            << std::setprecision(2) << an.integral_C_r_d_s.cwiseAbs().maxCoeff() << "\n"
            << std::fixed << std::setprecision(6) << an.integral_C_r_d_s << "\n\n";

  std::cout << "first-order attitude error in n (E, N, U), deg:\n"
            << "  per 1 deg/h bias; per 1e-3 of dK (0.1 % scale factor or 0.0573 deg misalignment)\n";
  std::cout << "  " << std::left << std::setw(10) << "source" << std::right << std::setw(28) << "peak |error| E N U"
            << std::setw(34) << "end of cycle E N U" << "\n";
  auto row = [](const motor::ErrorResponse& e) {
    std::cout << "  " << std::left << std::setw(10) << e.source << std::right << std::setprecision(5);
    for (int i = 0; i < 3; ++i) std::cout << std::setw(10) << e.peak_abs[i];
    std::cout << "    ";
    for (int i = 0; i < 3; ++i) std::cout << std::setw(10) << e.end_of_cycle[i];
    std::cout << "\n";
  };
  for (const auto& e : an.bias) row(e);
  for (const auto& e : an.dK) row(e);

  // The scenario's own gyro errors, one source at a time and together.
  std::cout << "\nbudget for the scenario's constant gyro errors (first order), deg:\n";
  Mat3 sf = Mat3::Zero();
  sf.diagonal() = sc.gyro.dK.diagonal();
  Mat3 mis = sc.gyro.dK;
  mis.diagonal().setZero();
  const struct { const char* name; Vec3 b; Mat3 dK; } cases[] = {
      {"bias", sc.gyro.bias, Mat3::Zero()}, {"scale", Vec3::Zero(), sf}, {"misalign", Vec3::Zero(), mis}, {"all", sc.gyro.bias, sc.gyro.dK}};
  for (const auto& c : cases) {
    const motor::ErrorTrajectory tr = motor::propagate_first_order(sc.scheme, c.b, c.dK);
    Vec3 peak = Vec3::Zero();
    for (const Vec3& p : tr.phi_n_rad) peak = peak.cwiseMax(p.cwiseAbs());
    row({c.name, peak * kRadToDeg, tr.phi_n_rad.back() * kRadToDeg});
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rotahrs: dual-axis rotation MEMS AHRS tools (simulation studies, scheme checks)"};
  app.require_subcommand(1);

  SimArgs sim_args;
  auto* sim_cmd = app.add_subcommand("sim", "Run simulation studies (the paper's scenarios or your own)");
  sim_cmd->add_option("scenario", sim_args.scenarios, "Scenario names (see 'rotahrs scenarios') or .toml paths")->required();
  sim_cmd->add_option("--set", sim_args.overrides, "Override a scenario key: section.key=value (TOML value)");
  sim_cmd->add_option("--runs", sim_args.runs, "Monte Carlo runs (overrides run.runs)")->check(CLI::PositiveNumber);
  sim_cmd->add_option("--seed", sim_args.seed, "Base seed (overrides run.seed)")->check(CLI::NonNegativeNumber);
  sim_cmd->add_option("--jobs,-j", sim_args.jobs, "Worker threads (default: one per core)")->check(CLI::NonNegativeNumber);
  sim_cmd->add_option("--out", sim_args.out_dir, "Output folder (CSV, JSON, PNG per scenario)")->capture_default_str();
  sim_cmd->add_option("--scenario-dir", sim_args.scenario_dir, "Folder of scenario files");
  sim_cmd->add_flag("--json", sim_args.json, "Print JSON instead of the table");
  sim_cmd->add_flag("--no-plot", sim_args.no_plot, "Do not run gnuplot");
  sim_cmd->add_flag("--quiet,-q", sim_args.quiet, "No progress on the terminal");

  SchemeArgs scheme_args;
  auto* scheme_cmd = app.add_subcommand("scheme-check", "Judge a rotary scheme: cycle integral and first-order error per error source");
  scheme_cmd->add_option("scenario", scheme_args.scenario, "Scenario whose scheme and gyro errors to use")->capture_default_str();
  scheme_cmd->add_option("--set", scheme_args.overrides, "Override a scenario key, e.g. scheme.steps='[\"z+\",\"z-\"]'");
  scheme_cmd->add_option("--scenario-dir", scheme_args.scenario_dir, "Folder of scenario files");

  std::string list_dir;
  auto* list_cmd = app.add_subcommand("scenarios", "List the shipped scenarios");
  list_cmd->add_option("--scenario-dir", list_dir, "Folder of scenario files");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }

  try {
    if (*sim_cmd) return cmd_sim(sim_args);
    if (*scheme_cmd) return cmd_scheme_check(scheme_args);
    if (*list_cmd) {
      const std::string dir = list_dir.empty() ? sim::default_scenario_dir() : list_dir;
      for (const auto& n : sim::list_scenarios(dir)) {
        const sim::Scenario sc = sim::load_scenario(n, dir);
        std::cout << std::left << std::setw(24) << n << sc.description << "\n";
      }
      return 0;
    }
  } catch (const sim::ScenarioError& e) {
    std::cerr << "rotahrs: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "rotahrs: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
