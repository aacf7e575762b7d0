// The paper's studies (issue 2, "what it must show"), run on the shipped
// scenario files and judged against truth from the simulated rig.
#include <gtest/gtest.h>

#include <cmath>

#include "motor/scheme_analysis.hpp"
#include "sim/study.hpp"

using namespace rotahrs;
using namespace rotahrs::sim;

namespace {

StudyResult run(const std::string& name, const std::vector<std::string>& overrides = {}) {
  return run_study(load_scenario(name, default_scenario_dir(), overrides));
}

const ModeResult& mode(const StudyResult& r, TableMode m) {
  for (const auto& x : r.modes)
    if (x.mode == m) return x;
  throw std::runtime_error("mode missing");
}

double peak_abs(const AngleSummary& s) { return std::max(std::abs(s.max), std::abs(s.min)); }

// The first-order budget of docs/design.md sec. 5.5 for the scenario's own
// constant gyro errors (what `rotahrs scheme-check` prints): peak |phi| over
// a cycle per d axis, deg. Pitch is the tilt about d's x axis (E of the
// budget's d = n), roll about y (N), heading about z (U). The budget is
// itself held to an independent computation (tests/motor/test_scheme.cpp,
// SchemeAnalysis.BudgetMatchesAnIndependentComputation).
Vec3 first_order_budget_deg(const Scenario& sc) {
  const motor::ErrorTrajectory tr = motor::propagate_first_order(sc.scheme, sc.gyro.bias, sc.gyro.dK);
  Vec3 peak = Vec3::Zero();
  for (const Vec3& p : tr.phi_n_rad) peak = peak.cwiseMax(p.cwiseAbs() * kRadToDeg);
  return peak;
}

}  // namespace

// docs/design.md sec. 12.1 asks for 1e-3 deg; with ideal sensors the only
// error left is the integration's own (the coning correction and the Earth
// rate over 3600 s at 100 Hz) and rounding. Measured: at most 4.1e-10 deg
// rotating, 1.1e-9 deg fixed (heading); the bound is 1e-8 deg (was 1e-3),
// so an error in the Earth rate, coning or table removal of even 1e-8 of
// the table's turn shows.
TEST(PaperStudies, ErrorFreeImuStaysBelow1e8DegInBothModes) {
  const StudyResult r = run("error-free");
  for (const auto& m : r.modes)
    for (int a = 0; a < 3; ++a) EXPECT_LT(peak_abs(m.summary[a]), 1e-8) << to_string(m.mode) << " " << kAngleNames[a];
}

TEST(PaperStudies, ConstantErrorsAreBoundedWithRotationAndGrowWithout) {
  const StudyResult r = run("paper-constant");
  const ModeResult& rot = mode(r, TableMode::kRotating);
  const ModeResult& fix = mode(r, TableMode::kFixed);
  const Vec3 budget = first_order_budget_deg(r.scenario);
  for (int a = 0; a < 3; ++a) {
    SCOPED_TRACE(kAngleNames[a]);
    // The rotating peak within 10 % of the first-order budget (was: below
    // 2 deg). Measured 1.419 / 1.663 / 1.977 deg against the budget's
    // 1.445 / 1.581 / 1.843 (-1.8 / +5.2 / +7.3 %): the rest is what the
    // budget leaves out, the products of the 0.6 deg misalignments with the
    // 1-2 deg error itself and the Earth rate's turn of the error. The run is
    // deterministic (no noise), so the margin is for that model error alone.
    EXPECT_NEAR(peak_abs(rot.summary[a]), budget[a], 0.10 * budget[a]);
    EXPECT_GE(std::abs(fix.summary[a].final_error), 10.0);
    EXPECT_GE(peak_abs(fix.summary[a]) / peak_abs(rot.summary[a]), 5.0);
    // No growth from cycle to cycle: the last cycle's peak is within 10 % of the first's.
    EXPECT_LE(rot.summary[a].last_cycle_peak, 1.1 * rot.summary[a].first_cycle_peak + 0.02);
  }
}

// The bias-only peaks against the budget for 15 deg/h (0.061 / 0.055 /
// 0.094 deg, docs/design.md sec. 5.5; was: below 0.2 deg). With 0.1 deg of
// error the second-order terms are 1e-3 of it; what the budget leaves out is
// the Earth rate turning the error within a cycle, at most w_ie T = 7.3e-5
// rad/s x 128 s = 0.9 %. Measured 0.0609 / 0.0556 / 0.0946 deg against
// 0.0610 / 0.0554 / 0.0943 (within 0.5 %); the bound is 2 %, twice w_ie T
// (the issue asks for 10 %).
TEST(PaperStudies, BiasAlonePeaksWithinTwoPercentOfItsBudget) {
  const StudyResult r = run("paper-sources-bias");
  const Vec3 budget = first_order_budget_deg(r.scenario);
  EXPECT_NEAR(budget.z(), 0.094, 0.001) << "the budget of docs/design.md sec. 5.5";
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(peak_abs(r.modes[0].summary[a]), budget[a], 0.02 * budget[a]) << kAngleNames[a];
}

TEST(PaperStudies, NoiseEnvelopeFollowsAngleRandomWalk) {
  const StudyResult r = run("paper-noise");
  const ModeResult& rot = mode(r, TableMode::kRotating);
  ASSERT_EQ(r.scenario.runs, 100);
  // Heading 1-sigma at 3600 s: theory N sqrt(t) = 0.54 deg.
  EXPECT_GE(rot.summary[2].sigma_final, 0.4);
  EXPECT_LE(rot.summary[2].sigma_final, 0.7);
  for (int a = 0; a < 3; ++a) {
    SCOPED_TRACE(kAngleNames[a]);
    // The mean error does not grow: rotation still cancels the constant
    // errors, the noise only widens the envelope.
    EXPECT_LE(rot.summary[a].last_cycle_peak, 1.1 * rot.summary[a].first_cycle_peak + 0.15);
  }
}

TEST(PaperStudies, MonteCarloIsDeterministicWhateverTheJobCount) {
  const Scenario sc = load_scenario("paper-noise", default_scenario_dir(), {"run.duration_s=300", "run.runs=6"});
  RunOptions one, two;
  one.jobs = 1;
  two.jobs = 2;
  const StudyResult a = run_study(sc, one), b = run_study(sc, two);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.modes[0].mean_deg[k], b.modes[0].mean_deg[k]);
}
