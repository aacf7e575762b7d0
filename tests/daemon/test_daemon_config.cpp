// The daemon's configuration (library rotahrs_daemon_config, without the
// daemon): modes parsed into enumerations, sim-only keys refused on hardware
// and replay backends naming key and line, the heading source's default per
// backend, estimator.gyro_cal and motor.scheme, and their mapping to the
// navigator's settings. Truth: the documented messages and the paper's scheme.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "daemon/config.hpp"
#include "motor/scheme.hpp"
#include "tests/support/scratch_dir.hpp"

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
  EXPECT_EQ(range["estimator.heading_source"], "none, config, sim, gyrocompass");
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

// Issue 12, defect 4: a key of 40,000 dotted parts overflowed the TOML
// parser's stack. Size and depth are bounded before it, naming file and line.
TEST(DaemonConfig, DeepKeysNestingAndHugeTextAreRefusedBeforeTheParser) {
  std::string deep = "a";
  for (int i = 1; i < 40000; ++i) deep += ".a";
  EXPECT_EQ(error_of("[imu]\nrate_hz = 200.0\n" + deep + " = 1\n"),
            "t.toml:3: a dotted key deeper than 16 levels; not a rotahrsd configuration");
  EXPECT_EQ(error_of("[" + deep + "]\n"), "t.toml:1: a dotted key deeper than 16 levels; not a rotahrsd configuration");
  EXPECT_EQ(error_of("x = " + std::string(40000, '[') + std::string(40000, ']') + "\n"),
            "t.toml:1: arrays or inline tables nested deeper than 16 levels; not a rotahrsd configuration");
  EXPECT_EQ(error_of("x = " + std::string(40000, '{') + "\n"),
            "t.toml:1: arrays or inline tables nested deeper than 16 levels; not a rotahrsd configuration");
  // Dots and brackets inside strings and comments are not structure.
  EXPECT_EQ(error_of("[daemon]\nlog_file = \"" + deep + "\" # " + std::string(100, '[') + "\n[replay]\nlog = '''\n" +
                     deep + "\n'''\n"),
            "no error");
  EXPECT_EQ(error_of("[motor.encoder.outer]\noffset_deg = 1.5\n"), "no error");  // the deepest real section
  const std::string huge = "# " + std::string(kMaxConfigBytes, 'x') + "\n";
  EXPECT_EQ(error_of(huge), "t.toml: " + std::to_string(huge.size()) +
                                " bytes, more than the 1048576 a configuration "
                                "may have");
}

// Issue 12, defect 9: [evil] and other unknown sections, even empty, were accepted.
TEST(DaemonConfig, UnknownSectionsAreRefusedEvenEmptyNamingSectionAndLine) {
  EXPECT_EQ(error_of("[evil]\n"), "t.toml:1: section [evil]: unknown section (see rotahrsd --list-keys)");
  EXPECT_EQ(error_of("[imu]\nrate_hz = 200.0\n\n[evil]\n[motor]\n"),
            "t.toml:4: section [evil]: unknown section (see rotahrsd --list-keys)");
  EXPECT_EQ(error_of("[motor.evil]\n"), "t.toml:1: section [motor.evil]: unknown section (see rotahrsd --list-keys)");
  EXPECT_EQ(error_of("[imu.rate_hz]\n"),
            "t.toml:1: section [imu.rate_hz]: unknown section (see rotahrsd --list-keys)");  // a key, not a section
  EXPECT_EQ(error_of("[imu]\nevil = {}\n"), "t.toml:2: section [imu.evil]: unknown section (see rotahrsd --list-keys)");
  EXPECT_EQ(error_of("[imu]\n[motor.gpiod.outer]\n[motor.encoder]\n"), "no error");  // known ones, empty
}

// Issue 12, defect 14: a shm_name with '/' passed the check and failed at start.
TEST(DaemonConfig, ShmNameMustBeASharedMemoryNameNamingKeyAndLine) {
  auto shm = [](const std::string& name) { return error_of("[outputs]\nshm_name = \"" + name + "\"\n"); };
  EXPECT_EQ(shm("a/b"),
            "t.toml:2: key 'outputs.shm_name': must not contain '/' (a shm_open name, not a path), got "
            "\"a/b\" (3 characters)");
  EXPECT_NE(shm("/rotahrs").find("t.toml:2: key 'outputs.shm_name': must not contain '/'"), std::string::npos);
  for (const std::string bad : {" ", "  rotahrs", "rotahrs ", "a\\tb", "a\\nb", "\\u00e9t\\u00e9"})
    EXPECT_NE(shm(bad).find("t.toml:2: key 'outputs.shm_name': must be printable ASCII without blanks"),
              std::string::npos)
        << bad << ": " << shm(bad);
  EXPECT_NE(shm("..").find("t.toml:2: key 'outputs.shm_name': must not be \".\" or \"..\""), std::string::npos);
  EXPECT_NE(shm(std::string(201, 'x')).find("t.toml:2: key 'outputs.shm_name': must be at most 200 characters"),
            std::string::npos);
  EXPECT_EQ(shm(std::string(200, 'x')), "no error");
  EXPECT_EQ(shm(""), "no error");  // off
  EXPECT_EQ(shm("rotahrs-test_2.a"), "no error");
}

// A segment the group or others may write is refused by every reader
// (docs/security.md): the daemon must not start with a mode that makes it so.
TEST(DaemonConfig, ShmModeThatLetsOthersWriteIsRefusedNamingTheKey) {
  for (const char* mode : {"0o660", "0o666", "0o642"})
    EXPECT_NE(error_of(std::string("[outputs]\nshm_mode = ").append(mode).append("\n"))
                  .find("t.toml:2: key 'outputs.shm_mode': must not let the group or others write"),
              std::string::npos)
        << mode;
  EXPECT_EQ(error_of("[outputs]\nshm_mode = 0o640\n"), "no error");
  EXPECT_EQ(error_of("[outputs]\nshm_mode = 0o600\n"), "no error");
}

namespace {

std::string load_error(const std::string& path) {
  try {
    load_config(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

std::filesystem::path temp_dir(const char* name) {
  return rotahrs::testing::scratch_dir(std::string("config-") + name);
}

}  // namespace

// Issue 12, defects 4 and 8: an empty file or a directory passed as a valid
// configuration (the built-in simulator); /dev/zero was read until bad_alloc.
TEST(DaemonConfig, LoadRefusesEmptyFilesDirectoriesAndEndlessDevicesNamingThePath) {
  const auto dir = temp_dir("load");
  const std::string empty = (dir / "empty.toml").string(), comments = (dir / "comments.toml").string();
  std::ofstream(empty).flush();
  std::ofstream(comments) << "# nothing but a comment\n\n";
  EXPECT_EQ(load_error(empty), empty +
                                   ": no keys or sections (an empty file); give at least one key, or no --config for "
                                   "the built-in simulated rig");
  EXPECT_NE(load_error(comments).find(comments + ": no keys or sections"), std::string::npos);
  EXPECT_EQ(load_error(dir.string()), dir.string() + ": is a directory, not a configuration file");
  EXPECT_EQ(load_error("/dev/zero"),
            "/dev/zero: more than 1048576 bytes; not a configuration file (a configuration is a few KiB)");
  EXPECT_NE(load_error((dir / "missing.toml").string()).find("missing.toml: cannot read the file"), std::string::npos);
  const std::string ok = (dir / "ok.toml").string();
  std::ofstream(ok) << "[imu]\n";
  EXPECT_EQ(load_error(ok), "no error");
}

TEST(DaemonConfig, NmeaKeysAreCheckedTalkerAddressBaudAndRateAgainstTheLine) {
  EXPECT_EQ(error_of("[nmea]\ntalker = \"HE\"\nudp_address = \"127.0.0.1:10110\"\nrate_hz = 50.0\n"), "no error");
  EXPECT_EQ(error_of("[nmea]\ntalker = \"he\"\n"),
            "t.toml:2: key 'nmea.talker': must be two upper-case letters A-Z (e.g. \"IN\"), got \"he\"");
  EXPECT_EQ(error_of("[nmea]\nrate_hz = 60.0\n"), "t.toml:2: key 'nmea.rate_hz': must be in [1, 50] Hz, got 60");
  for (const char* bad : {"localhost:10110", "127.0.0.1", "127.0.0.1:0", "127.0.0.1:70000", "1.2.3:4"})
    EXPECT_NE(error_of(std::string("[nmea]\nudp_address = \"") + bad + "\"\n").find("must be \"a.b.c.d:port\""),
              std::string::npos)
        << bad;
  // One peer only: broadcast and multicast would reach every host on the link.
  EXPECT_NE(error_of("[nmea]\nudp_address = \"255.255.255.255:10110\"\n").find("not a unicast address"),
            std::string::npos);
  EXPECT_NE(error_of("[nmea]\nudp_address = \"239.1.2.3:10110\"\n").find("not a unicast address"), std::string::npos);
  EXPECT_EQ(error_of("[nmea]\nserial_baud = 12345\n"),
            "t.toml:2: key 'nmea.serial_baud': must be one of 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, "
            "921600, got 12345");
  // 4800 baud carries 480 bytes/s: 3.75 epochs of 128 bytes.
  EXPECT_EQ(error_of("[nmea]\nserial_device = \"/dev/ttyS0\"\nserial_baud = 4800\nrate_hz = 10.0\n"),
            "t.toml:4: key 'nmea.rate_hz': too high for nmea.serial_baud 4800: at most 3.75 Hz (128 bytes per epoch)");
  EXPECT_EQ(error_of("[nmea]\nserial_device = \"/dev/ttyS0\"\nserial_baud = 4800\nrate_hz = 3.0\n"), "no error");
}

// heading_source = "gyrocompass" reaches the Navigator with its budget and
// target; what it cannot do is refused naming the key (issue 13).
TEST(DaemonConfig, GyrocompassHeadingSourceMapsToTheNavigatorAndBadValuesAreRefused) {
  const DaemonConfig c = parse_config(
      "[estimator]\nheading_source = \"gyrocompass\"\ngyrocompass_budget_s = 640.0\n"
      "gyrocompass_target_sigma_deg = 1.5\n",
      "gc.toml");
  EXPECT_EQ(c.estimator.heading_source, HeadingSource::kGyrocompass);
  const rotahrs::NavigatorSettings n = navigator_settings(c);
  EXPECT_EQ(n.heading_source, rotahrs::InitialHeading::kGyrocompass);
  EXPECT_FALSE(n.heading_known);
  EXPECT_EQ(n.gyrocompass_budget_s, 640.0);
  EXPECT_EQ(n.gyrocompass_target_sigma_deg, 1.5);
  EXPECT_EQ(rotahrs::navigator_settings_refusal(n), nullptr);
  const std::string head = "[estimator]\nheading_source = \"gyrocompass\"\n";
  auto refused = [&](const std::string& body, const std::string& what) {
    EXPECT_NE(error_of(head + body).find(what), std::string::npos) << error_of(head + body);
  };
  refused("latitude_deg = -85.0\n", "t.toml:3: key 'estimator.latitude_deg': gyrocompassing needs |latitude| <= 80");
  refused("gyrocompass_budget_s = 0.0\n",
          "t.toml:3: key 'estimator.gyrocompass_budget_s': gyrocompassing needs a "
          "time budget > 0 s");
  refused("level_mode = \"static\"\n", "t.toml:3: key 'estimator.level_mode': must be \"cycle\"");
}

// The filter's sensor model is the IMU's datasheet: a hardware config sets it
// under [estimator.ekf], and it reaches the navigator the daemon runs.
TEST(DaemonConfig, EkfKeysReachTheNavigatorAndOutOfRangeValuesAreRefused) {
  const DaemonConfig c = parse_config(
      "[estimator]\nlevel_max_missing_fraction = 0.1\n[estimator.ekf]\ngyro_bias_drift_rad_s = 1e-5\n"
      "gyro_bias_tau_s = 300.0\nchi2_gate = 11.34\nlevelled_sigma_min_deg = 0.05\n",
      "ekf.toml");
  const rotahrs::NavigatorSettings n = navigator_settings(c);
  EXPECT_EQ(n.level_max_missing_fraction, 0.1);
  EXPECT_EQ(n.ekf.gyro_bias_drift_rad_s, 1e-5);
  EXPECT_EQ(n.ekf.gyro_bias_tau_s, 300.0);
  EXPECT_EQ(n.ekf.chi2_gate, 11.34);
  EXPECT_EQ(n.ekf.levelled_sigma_min_deg, 0.05);
  EXPECT_EQ(n.ekf.norm_gate_m_s2, rotahrs::EkfSettings{}.norm_gate_m_s2);  // not set: the default
  EXPECT_NE(error_of("[estimator.ekf]\nchi2_gate = 0.5\n").find("t.toml:2: key 'estimator.ekf.chi2_gate'"),
            std::string::npos)
      << error_of("[estimator.ekf]\nchi2_gate = 0.5\n");
  EXPECT_NE(error_of("[estimator.ekf]\ngyro_bias_tau = 3.0\n").find("estimator.ekf.gyro_bias_tau"), std::string::npos)
      << error_of("[estimator.ekf]\ngyro_bias_tau = 3.0\n");
}

// The loops' rates against each other (daemon/config.cpp's cross-key checks):
// the navigator interpolates the encoder angles at each IMU sample, so the
// motor loop must sample at least as often as the IMU (and the estimator
// poll as often, or its rings fill). Refused naming the key and its line.
TEST(DaemonConfig, LoopRatesBelowTheImuRateAreRefusedNamingTheKey) {
  EXPECT_EQ(error_of("[imu]\nrate_hz = 200.0\n[motor]\nrate_hz = 199.0\n"),
            "t.toml:4: key 'motor.rate_hz': must be >= imu.rate_hz (encoder angles bracket every IMU sample)");
  EXPECT_EQ(error_of("[imu]\nrate_hz = 200.0\n[estimator]\npoll_rate_hz = 100.0\n"),
            "t.toml:4: key 'estimator.poll_rate_hz': must be >= imu.rate_hz");
  EXPECT_EQ(error_of("[imu]\nrate_hz = 200.0\n[motor]\nrate_hz = 200.0\n[estimator]\npoll_rate_hz = 200.0\n"),
            "no error");
}
