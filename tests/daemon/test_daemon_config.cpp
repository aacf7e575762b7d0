// The daemon's configuration (library rotahrs_daemon_config, without the
// daemon): modes parsed into enumerations, sim-only keys refused on hardware
// and replay backends naming key and line, the heading source's default per
// backend, estimator.gyro_cal and motor.scheme, and their mapping to the
// navigator's settings. Truth: the documented messages and the paper's scheme.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "daemon/config.hpp"
#include "motor/scheme.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

namespace {

std::string error_of(const std::string& text) {
  try {
    parse_config(text, "t.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// A non-simulated backend (and what it needs to pass the other checks), as the first lines of a file.
struct Backend {
  const char* text;
  const char* named;  // as the refusal names the pair
};
const Backend kNotSim[] = {
    {"[imu]\nbackend = \"iio\"\n", "imu.backend = \"iio\", motor.backend = \"sim\""},
    {"[motor]\nbackend = \"gpiod\"\n", "imu.backend = \"sim\", motor.backend = \"gpiod\""},
    {"[imu]\nbackend = \"replay\"\n[motor]\nbackend = \"replay\"\n[replay]\nlog = \"x\"\n",
     "imu.backend = \"replay\", motor.backend = \"replay\""},
};

int lines_of(const std::string& s) {
  int n = 0;
  for (const char c : s) n += c == '\n' ? 1 : 0;
  return n;
}

}  // namespace

TEST(DaemonConfig, SimOnlyKeysAreRefusedWithAHardwareOrReplayBackendNamingKeyAndLine) {
  for (const Backend& b : kNotSim) {
    const std::string head = b.text;
    const std::string line = std::to_string(lines_of(head) + 2);  // after the head and a [section] line
    EXPECT_EQ(error_of(head + "[sim]\nheading_deg = 12.0\n"),
              "t.toml:" + line + ": key 'sim.heading_deg': a [sim] key is for the simulated rig only, refused with " +
                  b.named + "; remove it");
    EXPECT_EQ(error_of(head + "[sim]\nseed = 7\n"),
              "t.toml:" + line + ": key 'sim.seed': a [sim] key is for the simulated rig only, refused with " +
                  b.named + "; remove it");
    EXPECT_EQ(error_of(head + "[estimator]\nheading_source = \"sim\"\n"),
              "t.toml:" + line +
                  ": key 'estimator.heading_source': \"sim\" (the simulator's truth) is for the simulated rig only, "
                  "refused with " +
                  b.named + "; use \"config\" (estimator.heading_deg) or \"none\" (unknown until set-heading)");
    EXPECT_EQ(error_of(head + "[estimator]\nheading_source = \"config\"\nheading_deg = 90.0\n"), "no error");
  }
  // The simulated rig takes both.
  EXPECT_EQ(error_of("[sim]\nheading_deg = 12.0\nseed = 7\n[estimator]\nheading_source = \"sim\"\n"), "no error");
}

TEST(DaemonConfig, HeadingSourceDefaultsToTheSimulatorOnlyOnTheSimulatedRig) {
  const DaemonConfig sim = parse_config("", "t.toml");
  EXPECT_EQ(sim.estimator.heading_source, HeadingSource::kSim);
  EXPECT_TRUE(navigator_settings(sim).heading_known);
  EXPECT_EQ(navigator_settings(sim).heading_deg, sim.sim.heading_deg);
  for (const Backend& b : kNotSim) {
    const DaemonConfig hw = parse_config(b.text, "t.toml");
    EXPECT_EQ(hw.estimator.heading_source, HeadingSource::kNone) << b.text;
    EXPECT_FALSE(navigator_settings(hw).heading_known) << b.text;
  }
  const DaemonConfig given = parse_config(
      "[motor]\nbackend = \"gpiod\"\n[estimator]\nheading_source = \"config\"\nheading_deg = 271.5\n", "t.toml");
  EXPECT_EQ(given.estimator.heading_source, HeadingSource::kConfig);
  EXPECT_TRUE(navigator_settings(given).heading_known);
  EXPECT_EQ(navigator_settings(given).heading_deg, 271.5);
  // "none" is allowed on the simulated rig too (a run without a heading reference).
  EXPECT_FALSE(navigator_settings(parse_config("[estimator]\nheading_source = \"none\"\n", "t.toml")).heading_known);
}

TEST(DaemonConfig, ModesAreParsedIntoEnumerationsFromOneTokenList) {
  const DaemonConfig c = parse_config(
      "[daemon]\nlog_level = \"warn\"\n[imu]\nbackend = \"iio\"\n[motor]\nbackend = \"gpiod\"\n[motor.encoder]\nkind = "
      "\"quadrature\"\n[estimator]\nlevel_mode = \"static\"\nheading_source = \"config\"\n",
      "t.toml");
  EXPECT_EQ(c.daemon.log_level, LogLevel::kWarn);
  EXPECT_EQ(c.imu.backend, ImuBackend::kIio);
  EXPECT_EQ(c.motor.backend, MotorBackend::kGpiod);
  EXPECT_EQ(c.motor.encoder.kind, EncoderKind::kQuadrature);
  EXPECT_EQ(c.estimator.level_mode, LevelMode::kStatic);
  EXPECT_EQ(c.estimator.heading_source, HeadingSource::kConfig);
  // The range column of --list-keys is the token list, in its order.
  std::map<std::string, std::string> range;
  for (const KeyDoc& k : config_keys()) range[k.key] = k.range;
  EXPECT_EQ(range["imu.backend"], "sim, iio, replay");
  EXPECT_EQ(range["estimator.heading_source"], "none, config, sim");
  EXPECT_STREQ(to_string(EncoderKind::kOpenLoop), "open-loop");
  EXPECT_EQ(parse_mode<EncoderKind>("open-loop"), EncoderKind::kOpenLoop);
  EXPECT_EQ(parse_mode<EncoderKind>("open_loop"), std::nullopt);
  EXPECT_EQ(error_of("[motor.encoder]\nkind = \"optical\"\n"),
            "t.toml:2: key 'motor.encoder.kind': must be one of open-loop, counter, quadrature, got \"optical\"");
  EXPECT_EQ(error_of("[daemon]\nlog_level = 3\n"), "t.toml:2: key 'daemon.log_level': expected a string");
}

TEST(DaemonConfig, GyroCalIsParsedIntoTheNavigatorSettings) {
  EXPECT_FALSE(navigator_settings(parse_config("", "t.toml")).gyro_cal);
  EXPECT_TRUE(navigator_settings(parse_config("[estimator]\ngyro_cal = true\n", "t.toml")).gyro_cal);
  EXPECT_EQ(error_of("[estimator]\n\ngyro_cal = \"on\"\n"),
            "t.toml:3: key 'estimator.gyro_cal': expected true or false");
}

TEST(DaemonConfig, MotorSchemeIsParsedByTheSchemeParserAndDrivesTheLevellingWindow) {
  // Default: the paper's 16 steps, each turning 180 deg in motor.step_duration_s.
  const DaemonConfig def = parse_config("[motor]\nstep_duration_s = 2.0\n", "t.toml");
  const motor::RotaryScheme paper = motor::RotaryScheme::paper16(2.0);
  const motor::RotaryScheme got = rotary_scheme(def.motor);
  ASSERT_EQ(got.steps.size(), paper.steps.size());
  for (std::size_t i = 0; i < got.steps.size(); ++i) {
    EXPECT_EQ(got.steps[i].gimbal, paper.steps[i].gimbal) << i;
    EXPECT_EQ(got.steps[i].sense, paper.steps[i].sense) << i;
    EXPECT_EQ(got.steps[i].angle_deg, 180.0) << i;
    EXPECT_EQ(got.steps[i].duration_s, 2.0) << i;
  }
  EXPECT_EQ(navigator_settings(def).level_window_s, 32.0);  // one cycle of levelling

  // A four-step scheme: 4 x 3 s, whichever of the two keys the file gives first.
  for (const char* text : {"[motor]\nscheme = [\"z+\", \"y+\", \"z-\", \"y-\"]\nstep_duration_s = 3.0\n",
                           "[motor]\nstep_duration_s = 3.0\nscheme = [\"z+\", \"y+\", \"z-\", \"y-\"]\n"}) {
    const DaemonConfig c = parse_config(text, "t.toml");
    const motor::RotaryScheme s = rotary_scheme(c.motor);
    ASSERT_EQ(s.steps.size(), 4u) << text;
    EXPECT_EQ(motor::step_token(s.steps[1]), "y+");
    EXPECT_EQ(s.cycle_s(), 12.0);
    EXPECT_EQ(navigator_settings(c).level_window_s, 12.0);
  }

  // Bad schemes: the scheme parser's messages, with the key and line.
  EXPECT_EQ(error_of("[motor]\n\nscheme = [\"z+\", \"x-\"]\n"),
            "t.toml:3: key 'motor.scheme': scheme step 2 'x-': expected a gimbal (z or y) and a sense (+ or -), e.g. "
            "\"z+\"");
  EXPECT_EQ(error_of("[motor]\nscheme = []\n"), "t.toml:2: key 'motor.scheme': the scheme has no steps");
  EXPECT_NE(error_of("[motor]\nscheme = [\"z+\", \"y+\"]\n")
                .find("t.toml:2: key 'motor.scheme': the scheme does not "
                      "return to its start"),
            std::string::npos);
  EXPECT_EQ(error_of("[motor]\nscheme = \"z+ z-\"\n"),
            "t.toml:2: key 'motor.scheme': expected an array of step tokens, e.g. [\"z+\", \"y+\", \"z-\", \"y-\"]");
  EXPECT_EQ(error_of("[motor]\nscheme = [\n  \"z+\",\n  7,\n]\n"),
            "t.toml:4: key 'motor.scheme': expected step tokens (strings) such as \"z+\"");
}
