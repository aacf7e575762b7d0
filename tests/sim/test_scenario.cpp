// Scenario files: defaults, overrides and every kind of bad input, each with a
// message naming the key.
#include <gtest/gtest.h>

#include "sim/scenario.hpp"

using namespace rotahrs;
using namespace rotahrs::sim;

namespace {

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_scenario(text, "test.toml", overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Scenario, DefaultsAndUnits) {
  const Scenario s = parse_scenario(
      "[gyro]\nbias_deg_h = 15\nscale_factor_ppm = [2000, 0, 0]\n"
      "misalignment_deg = [1, 0, 0, 0, 0, 0]\nnoise_deg_s_rthz = 0.009\n",
      "x.toml");
  EXPECT_EQ(s.name, "x");
  EXPECT_DOUBLE_EQ(s.duration_s, 3600.0);
  EXPECT_EQ(s.modes.size(), 2u);
  EXPECT_NEAR(s.gyro.bias.z(), 15.0 * kDegToRad / 3600.0, 1e-18);
  EXPECT_DOUBLE_EQ(s.gyro.dK(0, 0), 2e-3);
  EXPECT_NEAR(s.gyro.dK(0, 1), kDegToRad, 1e-15);
  EXPECT_NEAR(s.gyro.noise_density, 0.009 * kDegToRad, 1e-18);
  EXPECT_EQ(s.scheme.steps.size(), 16u);
}

TEST(Scenario, OverridesReplaceAndAdd) {
  const Scenario s =
      parse_scenario("[run]\nruns = 3\n", "x.toml",
                     {"run.runs=7", "run.modes=[\"fixed\"]", "motion.kind=swing", "gyro.bias_deg_h=[1,2,3]"});
  EXPECT_EQ(s.runs, 7);
  ASSERT_EQ(s.modes.size(), 1u);
  EXPECT_EQ(s.modes[0], TableMode::kFixed);
  EXPECT_EQ(s.motion.kind, sensors::VehicleMotionSettings::Kind::kSwing);
  EXPECT_NEAR(s.gyro.bias.y(), 2.0 * kDegToRad / 3600.0, 1e-18);
}

TEST(Scenario, CustomSchemeFromTokens) {
  const Scenario s =
      parse_scenario("[scheme]\nsteps = [\"z+\", \"z-\", \"y+\", \"y-\"]\nstep_duration_s = 4\n", "x.toml");
  EXPECT_EQ(s.scheme.steps.size(), 4u);
  EXPECT_DOUBLE_EQ(s.scheme.cycle_s(), 16.0);
}

TEST(Scenario, BadInputNamesTheKey) {
  EXPECT_NE(error_of("[run]\nduration_s = -5\n").find("'run.duration_s' (line 2): must be > 0"), std::string::npos);
  EXPECT_NE(error_of("[run]\nduration_s = 0\n").find("run.duration_s"), std::string::npos);
  EXPECT_NE(error_of("[run]\nsample_rate_hz = nan\n").find("'run.sample_rate_hz' (line 2): must be finite"),
            std::string::npos);
  EXPECT_NE(error_of("[gyro]\nbais_deg_h = 1\n").find("'gyro.bais_deg_h' (line 2): unknown key"), std::string::npos);
  EXPECT_NE(error_of("[gyroscope]\nx = 1\n").find("'gyroscope'"), std::string::npos);
  EXPECT_NE(error_of("[run]\nmodes = [\"spinning\"]\n").find("unknown mode 'spinning'"), std::string::npos);
  EXPECT_NE(error_of("[run]\nruns = 2.5\n").find("run.runs"), std::string::npos);
  EXPECT_NE(error_of("[gyro]\nbias_deg_h = [1, 2]\n").find("expected 3 numbers"), std::string::npos);
  EXPECT_NE(error_of("[gyro]\nbias_deg_h = \"x\"\n").find("expected a number"), std::string::npos);
  EXPECT_NE(error_of("[scheme]\nsteps = [\"z+\", \"q-\"]\n").find("scheme.steps"), std::string::npos);
  EXPECT_NE(error_of("[scheme]\nsteps = [\"z+\"]\n").find("does not return"), std::string::npos);
  EXPECT_NE(error_of("[motion]\nkind = \"orbit\"\n").find("motion.kind"), std::string::npos);
  EXPECT_NE(error_of("[motion]\nkind = \"swing\"\nswing_frequency_hz = -1\n").find("swing_frequency_hz"),
            std::string::npos);
  EXPECT_NE(error_of("[run\n").find("test.toml (line 1)"), std::string::npos);
  EXPECT_NE(error_of("", {"run.duration_s=-1"}).find("(from --set)"), std::string::npos);
  EXPECT_NE(error_of("", {"noequals"}).find("expected section.key=value"), std::string::npos);
}

TEST(Scenario, ShippedScenariosAllLoad) {
  const auto names = list_scenarios(default_scenario_dir());
  ASSERT_GE(names.size(), 7u);
  for (const auto& n : names) EXPECT_NO_THROW(load_scenario(n, default_scenario_dir())) << n;
  EXPECT_THROW(load_scenario("no-such-scenario", default_scenario_dir()), ScenarioError);
}
