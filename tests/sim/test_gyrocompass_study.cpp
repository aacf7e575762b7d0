// The gyrocompass scenario (issue 13) judged against the simulator's truth:
// the heading at navigation start over Monte Carlo runs has the spread of
// the angle random walk limit N / (Omega cos(lat) sqrt(T)), no mean error,
// and a reported 1-sigma that matches the spread. The CI version is short
// (a 16 s cycle, 10 cycles, 40 runs); the full study (>= 100 runs, 15-60
// min, latitudes 0-60 deg, both gyro grades) is the long-labelled variant
// (ROTAHRS_GYROCOMPASS_LONG).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "estimator/gyrocompass.hpp"
#include "sim/report.hpp"
#include "sim/study.hpp"

using namespace rotahrs;
using namespace rotahrs::sim;

namespace {

void expect_at_the_limit(const std::vector<std::string>& overrides, double tolerance) {
  const Scenario sc = load_scenario("gyrocompass", default_scenario_dir(), overrides);
  const StudyResult r = run_study(sc);
  ASSERT_EQ(r.modes.size(), 1u);
  const AlignmentSummary& a = r.modes[0].alignment;
  ASSERT_TRUE(a.present);
  ASSERT_EQ(a.runs_aligned, sc.runs);
  EXPECT_NEAR(a.aligned_s, sc.gyrocompass_budget_s, 1.0);
  // The limit from the scenario's own numbers, independently of the code's.
  const double limit_deg =
      sc.gyro.noise_density /
      (7.2921151467e-5 * std::cos(sc.rig.latitude_deg * kDegToRad) * std::sqrt(sc.gyrocompass_budget_s)) * kRadToDeg;
  EXPECT_NEAR(a.limit_deg, limit_deg, 1e-9 * limit_deg);
  EXPECT_NEAR(a.spread_deg / limit_deg, 1.0, tolerance);
  // The mean of n errors has a 1-sigma of spread / sqrt(n): 3 of those.
  EXPECT_LT(std::abs(a.mean_error_deg), 3.0 * a.spread_deg / std::sqrt(static_cast<double>(sc.runs)));
  // The reported 1-sigma is the spread, widened for the Student-t tails of
  // the noise from K whole cycles' scatter (3 K - 3 degrees of freedom).
  const double cycles = std::floor(sc.gyrocompass_budget_s / sc.scheme.cycle_s() + 1e-9);
  const double widened = cycles >= 2.0 ? student_t_coverage_factor(3.0 * cycles - 3.0) : 1.0;
  EXPECT_NEAR(a.reported_sigma_deg / (a.spread_deg * widened), 1.0, tolerance);
}

}  // namespace

#ifndef ROTAHRS_GYROCOMPASS_LONG

const std::vector<std::string> kShortStudy = {"scheme.step_duration_s=1", "estimator.gyrocompass_budget_s=160",
                                              "run.duration_s=170",       "run.output_interval_s=10",
                                              "run.sample_rate_hz=50",    "run.runs=40"};

TEST(GyrocompassStudy, ShortStudyReachesTheRandomWalkLimit) {
  // 40 runs give the spread to ~11 % (1-sigma): 35 % is 3 sigma.
  expect_at_the_limit(kShortStudy, 0.35);
}

// A gyro whose axes are misaligned by the paper's 0.6 deg, the scenario's
// 15 min budget ending 4 s into a turn of its eighth 128 s cycle: the turns
// leak into the other axes, which the scheme cancels over whole cycles
// only. Without the table as a rate reference north was 13.5 deg off at a
// 1-sigma of 4.2 (20 runs; with a 640 s budget, 5 whole cycles, 0.2 deg);
// the navigator runs the table gyro calibration whenever it gyrocompasses,
// whatever gyro_cal says.
TEST(GyrocompassStudy, MisalignedGyroAxesDoNotTurnNorth) {
  expect_at_the_limit(
      {"run.runs=40", "gyro.noise_deg_s_rthz=0.0016667", "gyro.misalignment_deg=[-0.6,-0.6,-0.6,-0.6,-0.6,0.6]"}, 0.35);
}

// The 1-sigma against time (the study's -sigma.csv and its figure): the
// limit column is N / (Omega cos(lat) sqrt(t)) at each row's time, and
// from two whole cycles on (the noise from their scatter) the spread
// follows it within 3 of its own 1-sigma (11 % with 40 runs), and so does
// the reported 1-sigma, widened for the Student-t tails of the few cycles
// that gave it.
TEST(GyrocompassStudy, TheSigmaAgainstTimeFollowsTheLimit) {
  const Scenario sc = load_scenario("gyrocompass", default_scenario_dir(), kShortStudy);
  const StudyResult r = run_study(sc);
  const std::filesystem::path csv = std::filesystem::temp_directory_path() / "rotahrs-gyrocompass-sigma-test.csv";
  ASSERT_TRUE(write_gyrocompass_sigma_csv(csv, r));
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t_s,limit_deg,rotating+ekf_heading_spread_deg,rotating+ekf_heading_reported_deg");
  int rows = 0, judged = 0;
  double last_t = 0.0;
  while (std::getline(in, line)) {
    double t = 0, limit = 0, spread = 0, reported = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &t, &limit, &spread, &reported), 4) << line;
    ++rows;
    last_t = t;
    const double closed_form = sc.gyro.noise_density /
                               (7.2921151467e-5 * std::cos(sc.rig.latitude_deg * kDegToRad) * std::sqrt(t)) * kRadToDeg;
    EXPECT_NEAR(limit, closed_form, 1e-6 * closed_form) << t;
    const double cycles = std::floor(t / sc.scheme.cycle_s() + 1e-9);
    if (cycles < 1.0) {  // no heading before the first whole cycle: none published, no spread
      EXPECT_TRUE(std::isnan(spread)) << t;
      EXPECT_EQ(reported, 180.0) << t;
    }
    if (cycles < 2.0) continue;
    ++judged;
    EXPECT_NEAR(spread / limit, 1.0, 0.35) << t;
    // The noise from K cycles' scatter has 3 K - 3 degrees of freedom; the
    // reported 1-sigma is widened for Student-t's tails (the factor is
    // checked against closed forms in tests/estimator/test_gyrocompass.cpp).
    const double nu = 3.0 * cycles - 3.0;
    EXPECT_NEAR(reported / (limit * student_t_coverage_factor(nu)), 1.0, 0.35) << t;
  }
  std::filesystem::remove(csv);
  EXPECT_EQ(rows, 16);  // every 10 s up to the 160 s budget
  EXPECT_DOUBLE_EQ(last_t, sc.gyrocompass_budget_s);
  EXPECT_GE(judged, 12);
  // A study that does not gyrocompass has no such file.
  StudyResult given = r;
  given.scenario.heading_source = InitialHeading::kGiven;
  EXPECT_FALSE(write_gyrocompass_sigma_csv(csv, given));
  EXPECT_FALSE(std::filesystem::exists(csv));
}

TEST(GyrocompassStudy, BadSettingsAreRefusedNamingTheKey) {
  auto refused = [](const std::vector<std::string>& overrides, const std::string& what) {
    try {
      load_scenario("gyrocompass", default_scenario_dir(), overrides);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused({"site.latitude_deg=85"}, "'site.latitude_deg' (from --set): gyrocompassing needs |latitude| <= 80 deg");
  refused({"estimator.gyrocompass_budget_s=0"},
          "'estimator.gyrocompass_budget_s' (from --set): gyrocompassing needs a "
          "time budget > 0 s");
  refused({"estimator.gyrocompass_target_sigma_deg=-1"}, "'estimator.gyrocompass_target_sigma_deg'");
  refused({"run.duration_s=900"}, "'run.duration_s' (from --set): must exceed estimator.gyrocompass_budget_s");
  refused({"estimator.heading_source=compass"}, "unknown heading source 'compass' (given, gyrocompass)");
}

#else

// The table: both grades, latitudes 0, 30, 60 deg, 15, 30, 60 min,
// 100 runs each; within 25 % of the limit.
TEST(GyrocompassStudy, FullStudyReachesTheRandomWalkLimit) {
  for (const char* noise : {"0.009", "0.0016667"})
    for (const char* latitude : {"0", "30", "60"})
      for (const int minutes : {15, 30, 60}) {
        const int budget_s = minutes * 60;
        SCOPED_TRACE(std::string("noise ") + noise + " deg/s/sqrt(Hz), latitude " + latitude + ", " +
                     std::to_string(minutes) + " min");
        expect_at_the_limit(
            {std::string("gyro.noise_deg_s_rthz=") + noise, std::string("site.latitude_deg=") + latitude,
             "estimator.gyrocompass_budget_s=" + std::to_string(budget_s),
             "run.duration_s=" + std::to_string(budget_s + 60)},
            0.25);
      }
}

#endif
