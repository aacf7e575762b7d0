// The paper's studies (issue 2, "what it must show"), run on the shipped
// scenario files and judged against truth from the simulated rig.
#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace

TEST(PaperStudies, ErrorFreeImuStaysBelowAMilliDegreeInBothModes) {
  const StudyResult r = run("error-free");
  for (const auto& m : r.modes)
    for (int a = 0; a < 3; ++a) EXPECT_LT(peak_abs(m.summary[a]), 1e-3) << to_string(m.mode) << " " << kAngleNames[a];
}

TEST(PaperStudies, ConstantErrorsAreBoundedWithRotationAndGrowWithout) {
  const StudyResult r = run("paper-constant");
  const ModeResult& rot = mode(r, TableMode::kRotating);
  const ModeResult& fix = mode(r, TableMode::kFixed);
  for (int a = 0; a < 3; ++a) {
    SCOPED_TRACE(kAngleNames[a]);
    EXPECT_LE(peak_abs(rot.summary[a]), 2.0);
    EXPECT_GE(std::abs(fix.summary[a].final_error), 10.0);
    EXPECT_GE(peak_abs(fix.summary[a]) / peak_abs(rot.summary[a]), 5.0);
    // No growth from cycle to cycle: the last cycle's peak is within 10 % of the first's.
    EXPECT_LE(rot.summary[a].last_cycle_peak, 1.1 * rot.summary[a].first_cycle_peak + 0.02);
  }
}

TEST(PaperStudies, BiasAloneStaysWithinAFifthOfADegree) {
  const StudyResult r = run("paper-sources-bias");
  for (int a = 0; a < 3; ++a) EXPECT_LE(peak_abs(r.modes[0].summary[a]), 0.2) << kAngleNames[a];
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
