// rotahrs sim / rotahrs scenarios: the simulation studies.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>

#include "sim/report.hpp"
#include "sim/scenario.hpp"
#include "sim/study.hpp"
#include "tools/commands.hpp"

namespace fs = std::filesystem;

namespace rotahrs::tools {
namespace {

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

int run_sim(const SimArgs& a) {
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
      opt.progress = [&](const std::string& label, int done, int total) {
        std::cerr << "\r  " << sc.name << " " << label << ": " << done << "/" << total << " runs" << std::flush;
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
    const fs::path sigma_csv = out / (sc.name + "-sigma.csv");
    if (sim::write_gyrocompass_sigma_csv(sigma_csv, r)) {
      plot_note += (plot_note.empty() ? "" : ", ") + sigma_csv.string();
      if (!a.no_plot) {
        const std::string why = sim::write_gyrocompass_sigma_plot(out, r, sigma_csv);
        plot_note += ", " + (why.empty() ? (out / (sc.name + "-sigma.png")).string() : "no figure: " + why);
      }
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

}  // namespace

Command add_sim_command(CLI::App& app) {
  auto a = std::make_shared<SimArgs>();
  auto* sub = app.add_subcommand("sim", "Run simulation studies (the paper's scenarios or your own)");
  sub->add_option("scenario", a->scenarios, "Scenario names (see 'rotahrs scenarios') or .toml paths")->required();
  sub->add_option("--set", a->overrides, "Override a scenario key: section.key=value (TOML value)");
  sub->add_option("--runs", a->runs, "Monte Carlo runs (overrides run.runs)")->check(CLI::PositiveNumber);
  sub->add_option("--seed", a->seed, "Base seed (overrides run.seed)")->check(CLI::NonNegativeNumber);
  sub->add_option("--jobs,-j", a->jobs, "Worker threads (default: one per core)")->check(CLI::NonNegativeNumber);
  sub->add_option("--out", a->out_dir, "Output folder (CSV, JSON, PNG per scenario)")->capture_default_str();
  sub->add_option("--scenario-dir", a->scenario_dir, "Folder of scenario files");
  sub->add_flag("--json", a->json, "Print JSON instead of the table");
  sub->add_flag("--no-plot", a->no_plot, "Do not run gnuplot");
  sub->add_flag("--quiet,-q", a->quiet, "No progress on the terminal");
  return {sub, [a] { return run_sim(*a); }};
}

Command add_scenarios_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* sub = app.add_subcommand("scenarios", "List the shipped scenarios");
  sub->add_option("--scenario-dir", *dir, "Folder of scenario files");
  return {sub, [dir] {
            const std::string d = dir->empty() ? sim::default_scenario_dir() : *dir;
            for (const auto& n : sim::list_scenarios(d)) {
              const sim::Scenario sc = sim::load_scenario(n, d);
              std::cout << std::left << std::setw(24) << n << sc.description << "\n";
            }
            return 0;
          }};
}

}  // namespace rotahrs::tools
