// rotahrs scheme-check: judge a rotary scheme before running it.
#include <iomanip>
#include <iostream>
#include <memory>

#include "motor/scheme_analysis.hpp"
#include "sim/scenario.hpp"
#include "tools/commands.hpp"

namespace rotahrs::tools {
namespace {

struct SchemeArgs {
  std::string scenario = "paper-constant";
  std::string scenario_dir;
  std::vector<std::string> overrides;
};

int run_scheme_check(const SchemeArgs& a) {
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
            << std::setw(34) << "end of cycle E N U"
            << "\n";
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
  const struct {
    const char* name;
    Vec3 b;
    Mat3 dK;
  } cases[] = {{"bias", sc.gyro.bias, Mat3::Zero()},
               {"scale", Vec3::Zero(), sf},
               {"misalign", Vec3::Zero(), mis},
               {"all", sc.gyro.bias, sc.gyro.dK}};
  for (const auto& c : cases) {
    const motor::ErrorTrajectory tr = motor::propagate_first_order(sc.scheme, c.b, c.dK);
    Vec3 peak = Vec3::Zero();
    for (const Vec3& p : tr.phi_n_rad) peak = peak.cwiseMax(p.cwiseAbs());
    row({c.name, peak * kRadToDeg, tr.phi_n_rad.back() * kRadToDeg});
  }
  return 0;
}

}  // namespace

Command add_scheme_check_command(CLI::App& app) {
  auto a = std::make_shared<SchemeArgs>();
  auto* sub = app.add_subcommand("scheme-check",
                                 "Judge a rotary scheme: cycle integral and first-order error per error source");
  sub->add_option("scenario", a->scenario, "Scenario whose scheme and gyro errors to use")->capture_default_str();
  sub->add_option("--set", a->overrides, "Override a scenario key, e.g. scheme.steps='[\"z+\",\"z-\"]'");
  sub->add_option("--scenario-dir", a->scenario_dir, "Folder of scenario files");
  return {sub, [a] { return run_scheme_check(*a); }};
}

}  // namespace rotahrs::tools
