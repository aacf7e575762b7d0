// The real rotahrsd binary as a child process: SIGTERM mid-step parks the
// table at home and exits 0 within the configured bound; bad configuration
// is refused naming key and line; the systemd unit verifies. Only the PIDs
// started here are signalled.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <pwd.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <thread>
#include <utility>

#include "daemon/config.hpp"
#include "daemon/state_file.hpp"
#include "record/log_writer.hpp"
#include "record/replay.hpp"
#include "tests/daemon/daemon_test_config.hpp"
#include "tests/support/isolation.hpp"
#include "tests/support/scratch_dir.hpp"

extern char** environ;

// AddressSanitizer builds (gcc says __SANITIZE_ADDRESS__, clang __has_feature).
#if defined(__SANITIZE_ADDRESS__)
#define ROTAHRS_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ROTAHRS_TEST_ASAN 1
#endif
#endif

namespace fs = std::filesystem;
using namespace rotahrs::daemon;

namespace {

fs::path temp_dir(const char* name) { return rotahrs::testing::scratch_dir(std::string("rotahrsd-bin-") + name); }

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Starts a child with stdout and stderr to `log`.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

// Waits for the child at most `bound`; kills it (by its PID) if it overruns. -1 on overrun.
int wait_exit(pid_t pid, std::chrono::duration<double> bound) {
  const auto until = std::chrono::steady_clock::now() + bound;
  int status = 0;
  while (std::chrono::steady_clock::now() < until) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

int run_to_exit(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = spawn(args, log);
  if (pid <= 0) return -2;
  return wait_exit(pid, std::chrono::seconds(30));
}

bool wait_for_text(const fs::path& log, const std::string& text, std::chrono::seconds bound) {
  const auto until = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < until) {
    if (read_text(log).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

// rotahrsd --check-config on a file <name> holding `text`: the exit code and what it printed.
std::pair<int, std::string> check_config(const char* name, const std::string& text) {
  const fs::path dir = temp_dir(name);
  const fs::path cfg = dir / name, log = dir / "log.txt";
  std::ofstream(cfg) << text;
  const int code = run_to_exit({ROTAHRSD_PATH, "--check-config", cfg.string()}, log);
  return {code, read_text(log)};
}

// The files of the record log the daemon wrote under `prefix` in `dir` (its name carries the start time).
std::vector<fs::path> record_log_files(const fs::path& dir, const std::string& prefix) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string p = e.path().string();
    if (p.starts_with(prefix + "-") && p.ends_with(".000000.rlog"))
      files = rotahrs::record::log_files(p.substr(0, p.size() - std::string(".000000.rlog").size()));
  }
  return files;
}

}  // namespace

TEST(Rotahrsd, SigtermMidStepParksAtHomeAndExitsZeroWithinTheBound) {
  const fs::path dir = temp_dir("sigterm");
  const fs::path cfg = dir / "short.toml", log = dir / "log.txt";
  std::ofstream(cfg) << short_daemon_config((dir / "state").string());
  const double bound_s = parse_config(read_text(cfg), cfg.string()).daemon.shutdown_bound_s;

  const pid_t pid = spawn({ROTAHRSD_PATH, "--config", cfg.string()}, log);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_text(log, "rotary scheme running", std::chrono::seconds(30))) << read_text(log);
  std::this_thread::sleep_for(std::chrono::milliseconds(2700));  // into the second 2 s step: the table is turning
  const auto t_term = std::chrono::steady_clock::now();
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  const int code = wait_exit(pid, std::chrono::duration<double>(bound_s + 10.0));
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_term).count();

  const std::string text = read_text(log);
  EXPECT_EQ(code, 0) << text;
  EXPECT_LE(took_s, bound_s);
  // It was away from home when told to stop ...
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      text, m, std::regex(R"(table parking: homing once at rest, from \(deg\) \(([-0-9.]+), ([-0-9.]+)\))")))
      << text;
  EXPECT_GT(std::max(std::abs(std::stod(m[1])), std::abs(std::stod(m[2]))), 5.0);
  // ... and is at home now, as the state file it persisted says.
  const auto st = read_state_file((dir / "state").string());
  ASSERT_TRUE(st.has_value());
  EXPECT_TRUE(st->parked);
  EXPECT_LT(std::abs(st->outer_z_deg), 0.2);
  EXPECT_LT(std::abs(st->inner_y_deg), 0.2);
  EXPECT_EQ(st->reason, "SIGTERM");
}

TEST(Rotahrsd, CheckConfigAcceptsTheShippedConfigs) {
  const fs::path dir = temp_dir("check-ok");
  for (const char* f : {"config/sim.toml", "config/hardware.toml.template"})
    EXPECT_EQ(run_to_exit({ROTAHRSD_PATH, "--check-config", std::string(SOURCE_DIR) + "/" + f}, dir / "log.txt"), 0)
        << f << ": " << read_text(dir / "log.txt");
}

TEST(Rotahrsd, CheckConfigNamesKeyAndLine) {
  const auto [code, text] = check_config("bad.toml", "[imu]\nrate_hz = 200.0\n\n[motor]\nstall_treshold_deg = 2.0\n");
  EXPECT_EQ(code, 2);
  EXPECT_NE(text.find("bad.toml:5"), std::string::npos) << text;
  EXPECT_NE(text.find("motor.stall_treshold_deg"), std::string::npos) << text;
}

TEST(Rotahrsd, CheckConfigRefusesASimOnlyKeyOnHardwareNamingKeyAndLine) {
  const auto [code, text] = check_config("hw.toml", "[imu]\nbackend = \"iio\"\n[sim]\ngyro_bias_deg_h = 15.0\n");
  EXPECT_EQ(code, 2);
  EXPECT_NE(text.find("hw.toml:4: key 'sim.gyro_bias_deg_h': a [sim] key is for the simulated rig only"),
            std::string::npos)
      << text;
}

// Issue 12, defects 4, 8, 9, 14: files that passed --check-config (or crashed
// it) are refused with exit 2 and a message naming the path; an empty file or
// a directory given to --config does not run the built-in simulator.
TEST(Rotahrsd, CheckConfigAndConfigRefuseFilesThatAreNoConfiguration) {
  const fs::path dir = temp_dir("not-config");
  std::string deep = "a";
  for (int i = 1; i < 40000; ++i) deep += ".a";
  const std::pair<const char*, std::string> files[] = {
      {"empty.toml", ""},
      {"deep.toml", deep + " = 1\n"},
      {"evil.toml", "[imu]\nrate_hz = 200.0\n[evil]\n"},
      {"shm.toml", "[outputs]\nshm_name = \"a/b\"\n"},
  };
  const std::pair<const char*, const char*> says[] = {
      {"empty.toml", ": no keys or sections"},
      {"deep.toml", ":1: a dotted key deeper than 16 levels"},
      {"evil.toml", ":3: section [evil]: unknown section"},
      {"shm.toml", ":2: key 'outputs.shm_name': must not contain '/'"},
  };
  for (std::size_t i = 0; i < std::size(files); ++i) {
    const fs::path cfg = dir / files[i].first;
    std::ofstream(cfg) << files[i].second;
    for (const char* mode : {"--check-config", "--config"}) {
      const int code = run_to_exit({ROTAHRSD_PATH, mode, cfg.string()}, dir / "log.txt");
      const std::string text = read_text(dir / "log.txt");
      EXPECT_EQ(code, 2) << mode << " " << cfg << ": " << text;
      EXPECT_NE(text.find(cfg.string() + says[i].second), std::string::npos) << mode << ": " << text;
    }
  }
  const fs::path sub = dir / "a-directory";
  fs::create_directories(sub);
  for (const std::string& path : {sub.string(), std::string("/dev/zero")})
    for (const char* mode : {"--check-config", "--config"}) {
      const int code = run_to_exit({ROTAHRSD_PATH, mode, path}, dir / "log.txt");  // bounded: 30 s
      const std::string text = read_text(dir / "log.txt");
      EXPECT_EQ(code, 2) << mode << " " << path << ": " << text;
      EXPECT_NE(text.find("rotahrsd: " + path + ": "), std::string::npos) << mode << ": " << text;
      EXPECT_EQ(text.find("state:"), std::string::npos) << "the daemon ran: " << text;
    }
  for (const char* mode : {"--check-config", "--config"}) {
    EXPECT_EQ(run_to_exit({ROTAHRSD_PATH, mode, ""}, dir / "log.txt"), 2) << mode << ": " << read_text(dir / "log.txt");
    EXPECT_NE(read_text(dir / "log.txt").find("no file named"), std::string::npos);
  }
}

// Issue 12, defect 4: rings of 1<<20 large records were allocated blindly
// (bad_alloc, or the OOM killer later); the start now checks them against the
// memory there is (here an address-space limit) and names the keys.
TEST(Rotahrsd, RingsLargerThanTheMemoryAreAStartErrorNamingTheKeys) {
#ifdef ROTAHRS_TEST_ASAN
  // AddressSanitizer reserves terabytes of shadow address space at start,
  // which no ulimit -v leaves it; DaemonStart.RingsAreCheckedAgainstTheMemory
  // BeforeAllocating covers the same check in-process.
  GTEST_SKIP() << "the binary cannot start under ulimit -v with AddressSanitizer";
#endif
  const fs::path dir = temp_dir("rings");
  const fs::path cfg = dir / "rings.toml", log = dir / "log.txt";
  std::ofstream(cfg) << short_daemon_config((dir / "state").string(),
                                            "[rings]\nimu_capacity = 1048576\nencoder_capacity = 1048576\n"
                                            "output_capacity = 1048576\nevent_capacity = 1048576\n");
  // 400 MiB of address space: the binary runs, the rings (528 MiB) do not fit.
  const std::string sh = std::string("ulimit -v 409600 && exec ") + ROTAHRSD_PATH + " --config " + cfg.string();
  const int code = run_to_exit({"/bin/sh", "-c", sh}, log);
  const std::string text = read_text(log);
  EXPECT_EQ(code, 1) << text;
  EXPECT_NE(text.find("start failed: the rings need "), std::string::npos) << text;
  EXPECT_NE(text.find("rings.output_capacity 1048576 x "), std::string::npos) << text;
  EXPECT_NE(text.find("MiB of memory available: lower the capacities"), std::string::npos) << text;
  EXPECT_EQ(text.find("bad_alloc"), std::string::npos) << text;
}

TEST(Rotahrsd, HardwareTemplateStartsWithoutAHeadingReference) {
  const std::string path = std::string(SOURCE_DIR) + "/config/hardware.toml.template";
  const DaemonConfig c = parse_config(read_text(path), path);
  EXPECT_EQ(c.estimator.heading_source, HeadingSource::kNone);
  EXPECT_FALSE(navigator_settings(c).heading_known);
}

// docs/daemon.md reproduces the key table; this keeps the two from drifting.
TEST(Rotahrsd, ListKeysIsTheTableInTheDocs) {
  const fs::path dir = temp_dir("list-keys");
  ASSERT_EQ(run_to_exit({ROTAHRSD_PATH, "--list-keys"}, dir / "keys.md"), 0);
  const std::string keys = read_text(dir / "keys.md");
  ASSERT_NE(keys.find("| `motor.scheme` |"), std::string::npos) << keys;
  EXPECT_NE(read_text(fs::path(SOURCE_DIR) / "docs/daemon.md").find(keys), std::string::npos)
      << "docs/daemon.md: paste the output of rotahrsd --list-keys into the key table";
}

// The shipped configurations comment each key with its help, unit, default
// and range: those comments are the key table's, line for line, or they
// drift (the gyrocompass once missed heading_source's range there).
TEST(Rotahrsd, ShippedConfigCommentsAreTheKeyTable) {
  std::map<std::string, std::string> expected;
  for (const KeyDoc& k : config_keys())
    expected[k.key] =
        "# " + k.help + ". Unit: " + k.unit + ". Default: " + k.default_value + ". Range: " + k.range + ".";
  const std::regex section(R"(^\[([a-z0-9_.]+)\]$)"), key_line(R"(^(?:# )?([a-z0-9_]+) = .*$)");
  for (const char* f : {"config/sim.toml", "config/hardware.toml.template", "fuzz/corpus/config/sim.toml"}) {
    std::istringstream in(read_text(fs::path(SOURCE_DIR) / f));
    std::string line, previous, table;
    int n = 0, checked = 0;
    for (; std::getline(in, line); previous = line) {
      ++n;
      std::smatch m;
      if (std::regex_match(line, m, section)) table = m[1];
      if (!std::regex_match(line, m, key_line) || previous.find(". Unit: ") == std::string::npos) continue;
      const std::string key = table + "." + m[1].str();
      ASSERT_TRUE(expected.count(key)) << f << ":" << n << ": " << key << " is no key";
      EXPECT_EQ(previous, expected[key]) << f << ":" << n - 1 << ": the comment of " << key;
      ++checked;
    }
    EXPECT_GT(checked, 50) << f;
  }
}

TEST(Config, OutOfRangeWrongTypeAndSyntaxErrorsNameKeyAndLine) {
  auto error_of = [](const std::string& text) {
    try {
      parse_config(text, "t.toml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("[imu]\n\nrate_hz = 5.0\n"), "t.toml:3: key 'imu.rate_hz': must be in [10, 4000] Hz, got 5");
  EXPECT_EQ(error_of("[estimator]\nlevel_mode = \"sometimes\"\n"),
            "t.toml:2: key 'estimator.level_mode': must be one of cycle, static, got \"sometimes\"");
  EXPECT_EQ(error_of("[rings]\nimu_capacity = \"big\"\n"), "t.toml:2: key 'rings.imu_capacity': expected an integer");
  EXPECT_EQ(error_of("[nonsense]\nx = 1\n"),
            "t.toml:1: section [nonsense]: unknown section (see rotahrsd --list-keys)");
  EXPECT_EQ(error_of("[imu]\nx = 1\n"), "t.toml:2: key 'imu.x': unknown key (see rotahrsd --list-keys)");
  EXPECT_NE(error_of("[imu\nrate_hz = 1\n").find("t.toml:1"), std::string::npos);
  EXPECT_NE(error_of("[motor]\nrate_hz = 100.0\n").find("motor.rate_hz"), std::string::npos);  // below the IMU rate
  // Parking from mid-turn: up to one 8 s step, then 180 deg at a 45 deg/s peak (8 s), + 1 s: 17 s.
  EXPECT_NE(error_of("[daemon]\nshutdown_bound_s = 16.0\n").find("needs > 17 s"), std::string::npos)
      << error_of("[daemon]\nshutdown_bound_s = 16.0\n");
  EXPECT_EQ(error_of("[daemon]\nshutdown_bound_s = 17.5\n"), "no error");
  EXPECT_EQ(error_of(""), "no error");  // the built-in defaults are a valid sim configuration
}

TEST(SystemdUnit, Verifies) {
  const char* analyze = "/usr/bin/systemd-analyze";
  if (access(analyze, X_OK) != 0) GTEST_SKIP() << "systemd-analyze not installed";
  // The unit is a template the install step fills with the installed paths
  // (cmake/InstallSystemFiles.cmake.in); here they point at this build.
  const fs::path dir = temp_dir("unit");
  std::string unit = read_text(fs::path(SOURCE_DIR) / "systemd/rotahrsd.service.in");
  const fs::path daemon(ROTAHRSD_PATH);
  unit = std::regex_replace(unit, std::regex("@ROTAHRS_SBINDIR@"), daemon.parent_path().string());
  unit = std::regex_replace(unit, std::regex("@ROTAHRS_CONFDIR@"), (fs::path(SOURCE_DIR) / "config").string());
  unit = std::regex_replace(unit, std::regex("@ROTAHRS_DOCDIR@"), (fs::path(SOURCE_DIR) / "docs").string());
  ASSERT_EQ(unit.find("@ROTAHRS_"), std::string::npos) << "a placeholder the install step does not fill:\n" << unit;
  ASSERT_NE(unit.find("ExecStart=" + daemon.string() + " --config "), std::string::npos) << unit;
  std::ofstream(dir / "rotahrsd.service") << unit;
  const fs::path log = dir / "verify.txt";
  EXPECT_EQ(run_to_exit({analyze, "verify", (dir / "rotahrsd.service").string()}, log), 0) << read_text(log);
  EXPECT_EQ(read_text(log), "") << "systemd-analyze verify warned";
}

namespace {

// Every record of a recorded log, replayed, judged against the simulator's
// truth (the static vehicle of the [sim] defaults): a record marked valid
// (navigating) must be within 3 sigma on each angle.
struct JudgedLog {
  std::uint64_t valid = 0, violations = 0;
  double worst_ratio = 0.0;
  double recovery_s = 0.0;      // the longest stretch not navigating after the first navigating record, s
  std::string violations_seen;  // the first few, for the failure message
  rotahrs::NavOutput last;
  rotahrs::record::ReplayResult replay;
};

JudgedLog judge_against_truth(const std::vector<fs::path>& files) {
  const SimSettings truth;
  JudgedLog j;
  std::int64_t left_ns = -1, first_nav_ns = -1;
  rotahrs::record::LogReader reader(files);
  j.replay =
      rotahrs::record::replay_log(reader, std::nullopt, [&](const rotahrs::NavOutput& o, const rotahrs::NavOutput*) {
        j.last = o;
        if (o.state != rotahrs::NavState::kNavigating) {
          if (first_nav_ns >= 0 && left_ns < 0) left_ns = o.t_ns;
          return;
        }
        if (first_nav_ns < 0) first_nav_ns = o.t_ns;
        if (left_ns >= 0) j.recovery_s = std::max(j.recovery_s, static_cast<double>(o.t_ns - left_ns) * 1e-9);
        left_ns = -1;
        ++j.valid;
        const double e[3] = {o.pitch_deg - truth.pitch_deg, o.roll_deg - truth.roll_deg,
                             rotahrs::wrap_deg_180(o.heading_deg - truth.heading_deg)};
        bool bad = false;
        for (std::size_t a = 0; a < 3; ++a) {
          const double ratio = std::abs(e[a]) / (3.0 * o.sigma_deg[a]);
          j.worst_ratio = std::max(j.worst_ratio, ratio);
          bad = bad || ratio > 1.0;
        }
        if (bad) ++j.violations;
      });
  return j;
}

}  // namespace

// The issue-12 freeze: the whole process stopped (SIGSTOP; a debugger or a VM
// pause does the same) for 3 s, then again for 10 s, while the table turns.
// Every record the daemon logged, replayed from its record log, is judged
// against the simulator's truth: one marked valid (navigating) is within 3
// sigma, the rest say they are not; the daemon comes back to navigating, and
// the log replays bit for bit.
TEST(Rotahrsd, AFrozenProcessNeverPublishesAWrongAttitudeMarkedValid) {
  const fs::path dir = temp_dir("freeze");
  const fs::path cfg = dir / "freeze.toml", log = dir / "log.txt";
  const std::string prefix = (dir / "run").string();
  std::ofstream(cfg) << short_daemon_config((dir / "state").string(),
                                            "[record]\nenabled = true\nprefix = \"" + prefix + "\"\n");
  const pid_t pid = spawn({ROTAHRSD_PATH, "--config", cfg.string()}, log);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_text(log, "rotary scheme running", std::chrono::seconds(30))) << read_text(log);
  for (const int freeze_s : {3, 10}) {
    std::this_thread::sleep_for(std::chrono::milliseconds(4300));  // mid-step: the table is turning
    ASSERT_EQ(kill(pid, SIGSTOP), 0);
    std::this_thread::sleep_for(std::chrono::seconds(freeze_s));
    ASSERT_EQ(kill(pid, SIGCONT), 0);
  }
  std::this_thread::sleep_for(std::chrono::seconds(5));  // levels again (1 s) and navigates
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(40)), 0) << read_text(log);

  const std::vector<fs::path> files = record_log_files(dir, prefix);
  ASSERT_FALSE(files.empty()) << read_text(log);
  const JudgedLog j = judge_against_truth(files);
  const std::uint64_t valid = j.valid, violations = j.violations;
  const double worst_ratio = j.worst_ratio;
  std::cout << "[ freeze ] " << valid << " of " << j.replay.live_outputs
            << " records marked valid, worst |error| / 3 sigma " << worst_ratio << ", " << violations << " violations, "
            << j.last.counters.realignments << " realignments, " << j.last.counters.table_unknown
            << " records without the table angle\n";
  EXPECT_GT(valid, 1000u);
  EXPECT_EQ(violations, 0u) << "worst |error| / 3 sigma " << worst_ratio;
  // It said so: records inside the freeze have no table angle (flagged, 1-sigma
  // 180 deg), and where the IMU ring overflowed (how far depends on how fast
  // the source catches up: under ASan it may not) the gap is not carried across.
  EXPECT_GT(j.last.counters.table_unknown, 0u);
  EXPECT_EQ(j.last.state, rotahrs::NavState::kNavigating);
  EXPECT_EQ(j.replay.identical, j.replay.live_outputs);
  EXPECT_TRUE(j.replay.clean());
}

// Issue 12's fault matrix on the daemon process itself: the simulated rig's
// own fault injection ([fault] keys) while the table turns, the daemon's
// threads, rings and recorder in the loop. The estimator-level matrix
// (tests/daemon/test_fault_matrix.cpp) runs the same faults through every
// lifecycle state; this runs each once through the real binary, and judges
// every record of its log, replayed, against the simulator's truth.
namespace {

struct ProcessFault {
  const char* name;
  std::string fault_keys;  // the [fault] section's lines
  double run_s;            // --run-for
};

void PrintTo(const ProcessFault& f, std::ostream* os) { *os << f.name; }

class DaemonProcessFaultMatrix : public ::testing::TestWithParam<ProcessFault> {};

}  // namespace

TEST_P(DaemonProcessFaultMatrix, EveryRecordMarkedValidIsWithinThreeSigmaAndItNavigatesAgain) {
  const ProcessFault& f = GetParam();
  const fs::path dir = temp_dir((std::string("fault-") + f.name).c_str());
  const fs::path cfg = dir / "fault.toml", log = dir / "log.txt";
  const std::string prefix = (dir / "run").string();
  std::ofstream(cfg) << short_daemon_config(
      (dir / "state").string(), "[record]\nenabled = true\nprefix = \"" + prefix + "\"\n[fault]\n" + f.fault_keys);
  std::ostringstream run_for;
  run_for << f.run_s;
  const pid_t pid = spawn({ROTAHRSD_PATH, "--config", cfg.string(), "--run-for", run_for.str()}, log);
  ASSERT_GT(pid, 0);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(static_cast<int>(f.run_s) + 60)), 0) << read_text(log);

  const std::vector<fs::path> files = record_log_files(dir, prefix);
  ASSERT_FALSE(files.empty()) << read_text(log);
  const JudgedLog j = judge_against_truth(files);
  const rotahrs::NavCounters& c = j.last.counters;
  std::cout << "[ " << f.name << " ] " << j.valid << " of " << j.replay.live_outputs
            << " records marked valid, worst |error| / 3 sigma " << j.worst_ratio << ", " << j.violations
            << " violations; gaps " << c.gaps << ", clock jumps " << c.clock_jumps << ", rejected " << c.rejected()
            << ", realignments " << c.realignments << ", table unknown " << c.table_unknown
            << "; navigating again after " << j.recovery_s << " s\n";
  EXPECT_GT(j.valid, 500u);
  EXPECT_EQ(j.violations, 0u) << "worst |error| / 3 sigma " << j.worst_ratio << "\n" << j.violations_seen;
  EXPECT_EQ(j.last.state, rotahrs::NavState::kNavigating);
  EXPECT_EQ(j.replay.identical, j.replay.live_outputs);
  EXPECT_TRUE(j.replay.clean());
  // The fault happened, and the estimator saw it.
  const std::string name = f.name;
  if (name.rfind("imu_gap", 0) == 0) {
    EXPECT_GT(c.gaps, 0u);
  }
  if (name.rfind("clock_jump", 0) == 0) {
    EXPECT_GT(c.clock_jumps, 0u);
  }
  if (name == "bad_samples") {
    EXPECT_GE(c.rejected(), 300u);
  }
}

// At 6.3 s the table turns (2 s steps from about 1.5 s after the start).
INSTANTIATE_TEST_SUITE_P(
    Faults, DaemonProcessFaultMatrix,
    ::testing::Values(ProcessFault{"imu_gap_0_5s", "imu_gap_at_s = 6.3\nimu_gap_for_s = 0.5\n", 14.0},
                      ProcessFault{"imu_gap_3s", "imu_gap_at_s = 6.3\nimu_gap_for_s = 3.0\n", 16.0},
                      ProcessFault{"imu_gap_10s", "imu_gap_at_s = 6.3\nimu_gap_for_s = 10.0\n", 23.0},
                      ProcessFault{"table_stall_3s", "stall_at_s = 6.3\nstall_for_s = 3.0\n", 16.0},
                      ProcessFault{"clock_jump_plus_5s", "clock_jump_at_s = 6.3\nclock_jump_s = 5.0\n", 14.0},
                      ProcessFault{"clock_jump_minus_5s", "clock_jump_at_s = 6.3\nclock_jump_s = -5.0\n", 14.0},
                      ProcessFault{"bad_samples", "bad_samples_at_s = 6.3\nbad_samples_count = 300\n", 14.0}),
    [](const ::testing::TestParamInfo<ProcessFault>& i) { return std::string(i.param.name); });

// Issue 18, end to end: rotahrsd with the daemon identity of `rotahrs
// security init` (outputs.dds_config), the rotahrs CLI with the reader and
// commander configurations. The wire domain is one claimed for this test
// (tests/support/isolation.hpp), written as the configs' Domain id; the
// clients take it from there as they do from CYCLONEDDS_URI.
TEST(Rotahrsd, SecureDdsAnswersTheCommanderRefusesTheReaderAndATamperedFile) {
  const rotahrs::test::DdsDomain domain;
  const fs::path dir = temp_dir("secure");
  const fs::path sec = dir / "sec", log = dir / "log.txt";
  fs::remove_all(sec);
  ASSERT_EQ(run_to_exit({ROTAHRS_CLI, "security", "init", sec.string()}, dir / "init.txt"), 0)
      << read_text(dir / "init.txt");
  for (const char* name : {"daemon", "reader", "commander"}) {
    std::string xml = read_text(sec / (std::string(name) + ".xml"));
    xml.replace(xml.find("<Domain id=\"any\">"), 17, "<Domain id=\"" + domain.str() + "\">");
    std::ofstream(sec / (std::string(name) + "-domain.xml")) << xml;
  }
  const fs::path cfg = dir / "secure.toml";
  std::ofstream(cfg) << short_daemon_config((dir / "state").string(), "",
                                            "shm_name = \"\"\ndds_domain = " + domain.str() + "\ndds_config = \"" +
                                                (sec / "daemon-domain.xml").string() + "\"\n");
  const pid_t pid = spawn({ROTAHRSD_PATH, "--config", cfg.string()}, log);
  ASSERT_GT(pid, 0);
  const auto rotahrs = [&](const std::string& identity, const std::vector<std::string>& args, const char* out) {
    std::vector<std::string> argv = {ROTAHRS_CLI};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.push_back("--dds-config");
    argv.push_back((sec / (identity + "-domain.xml")).string());
    return run_to_exit(argv, dir / out);
  };
  EXPECT_EQ(rotahrs("reader", {"dds-echo", "attitude", "-n", "3"}, "echo.txt"), 0) << read_text(dir / "echo.txt");
  EXPECT_NE(read_text(dir / "echo.txt").find("\"pitch_deg\""), std::string::npos) << read_text(dir / "echo.txt");
  EXPECT_NE(rotahrs("reader", {"cmd", "park"}, "reader.txt"), 0);
  EXPECT_NE(read_text(dir / "reader.txt").find("Not Allowed By Security"), std::string::npos)
      << read_text(dir / "reader.txt");
  EXPECT_EQ(rotahrs("commander", {"cmd", "park"}, "commander.txt"), 0) << read_text(dir / "commander.txt");
  EXPECT_NE(read_text(dir / "commander.txt").find("park: accepted"), std::string::npos)
      << read_text(dir / "commander.txt");
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(20)), 0) << read_text(log);
  const std::string text = read_text(log);
  int commands = 0;
  for (std::size_t at = text.find("command park from"); at != std::string::npos;
       at = text.find("command park from", at + 1))
    ++commands;
  EXPECT_EQ(commands, 1) << "only the commander's command reached the daemon: " << text;

  // A modified permissions document: the daemon does not start, and says which file.
  std::string perms = read_text(sec / "daemon_permissions.p7s");
  perms.replace(perms.find("rotahrs/command<"), 8, "rotahrsX");
  std::ofstream(sec / "daemon_permissions.p7s") << perms;
  EXPECT_NE(run_to_exit({ROTAHRSD_PATH, "--config", cfg.string()}, dir / "tampered.txt"), 0);
  EXPECT_NE(read_text(dir / "tampered.txt").find((sec / "daemon_permissions.p7s").string()), std::string::npos)
      << read_text(dir / "tampered.txt");
}

// Issue 13: with heading_source = "gyrocompass" and no heading from anywhere
// else, the real binary on the simulated rig levels, finds north from the
// Earth rate over one cycle (a low-noise gyro, so one cycle is enough) and
// navigates with a heading within 3 of its reported sigmas of the truth.
TEST(Rotahrsd, GyrocompassFindsNorthAndNavigatesWithinThreeSigma) {
  const fs::path dir = temp_dir("gyrocompass");
  const fs::path cfg = dir / "gyrocompass.toml", log = dir / "log.txt";
  const std::string prefix = (dir / "run").string();
  // 0.5 s steps (the shortest allowed): an 8 s cycle. Levelling takes one,
  // the gyrocompass five (12 degrees of freedom for its noise estimate):
  // its noise comes from the scatter of the cycles' Earth rates (with one
  // cycle only, from the per-sample residuals, which the encoders'
  // interpolation between motor samples inflates: honest, but 25 deg).
  std::ofstream(cfg) << short_daemon_config((dir / "state").string(),
                                            "gyro_noise_deg_s_rthz = 0.0002\n[record]\nenabled "
                                            "= true\nprefix = \"" +
                                                prefix + "\"\n",
                                            "shm_name = \"\"\ndds_enabled = false\n",
                                            "level_mode = \"cycle\"\nheading_source = \"gyrocompass\"\n"
                                            "gyrocompass_budget_s = 40.0\n",
                                            "0.5");
  const pid_t pid = spawn({ROTAHRSD_PATH, "--config", cfg.string()}, log);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_text(log, "rotary scheme running", std::chrono::seconds(30))) << read_text(log);
  // Bounded: a slow machine may take longer than the 16 s of IMU time.
  const bool navigating = wait_for_text(log, "navigating ", std::chrono::seconds(90));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(40)), 0) << read_text(log);
  ASSERT_TRUE(navigating) << read_text(log);

  const std::vector<fs::path> files = record_log_files(dir, prefix);
  ASSERT_FALSE(files.empty()) << read_text(log);
  const SimSettings truth;  // the static vehicle of the [sim] defaults
  bool reached = false;
  long known_while_aligning = 0, beyond_3_sigma_while_aligning = 0, method_missing = 0;
  double error_deg = 0.0, sigma_deg = 0.0, last_aligning_sigma_deg = 180.0;
  rotahrs::record::LogReader reader(files);
  const rotahrs::record::ReplayResult r =
      rotahrs::record::replay_log(reader, std::nullopt, [&](const rotahrs::NavOutput& o, const rotahrs::NavOutput*) {
        if (o.state == rotahrs::NavState::kAligning) {
          last_aligning_sigma_deg = o.sigma_deg[2];
          method_missing += o.flags.gyrocompassing ? 0 : 1;
          // The heading so far, once the fit has one: as right as its 1-sigma says.
          if (o.flags.heading_known) {
            ++known_while_aligning;
            if (std::abs(rotahrs::wrap_deg_180(o.heading_deg - truth.heading_deg)) > 3.0 * o.sigma_deg[2])
              ++beyond_3_sigma_while_aligning;
          }
        }
        if (o.state != rotahrs::NavState::kNavigating || reached) return;
        reached = true;
        EXPECT_TRUE(o.flags.heading_known);
        error_deg = rotahrs::wrap_deg_180(o.heading_deg - truth.heading_deg);
        sigma_deg = o.sigma_deg[2];
      });
  std::cout << "[ gyrocompass ] heading error " << error_deg << " deg, reported 1-sigma " << sigma_deg
            << " deg (last aligning record: " << last_aligning_sigma_deg << "; " << known_while_aligning
            << " aligning records with north)\n";
  ASSERT_TRUE(reached);
  EXPECT_EQ(method_missing, 0) << "every aligning record says it gyrocompasses";
  EXPECT_GT(known_while_aligning, 0);
  EXPECT_EQ(beyond_3_sigma_while_aligning, 0) << "of " << known_while_aligning;
  // The gyrocompass's 1-sigma, not 180 (unknown) nor the configured heading_sigma_deg.
  EXPECT_LT(sigma_deg, 10.0);
  EXPECT_LT(std::abs(error_deg), 3.0 * sigma_deg);
  EXPECT_EQ(r.identical, r.live_outputs);  // and a replay of the log agrees bit for bit
}

TEST(Rotahrsd, CheckConfigRefusesAGyrocompassItCannotDo) {
  const std::string base = "[imu]\nrate_hz = 200.0\n[estimator]\nheading_source = \"gyrocompass\"\n";
  const auto [code_lat, text_lat] = check_config("pole.toml", base + "latitude_deg = 85.0\n");
  EXPECT_EQ(code_lat, 2);
  EXPECT_NE(text_lat.find("pole.toml:5: key 'estimator.latitude_deg'"), std::string::npos) << text_lat;
  EXPECT_NE(text_lat.find("|latitude| <= 80 deg"), std::string::npos) << text_lat;
  const auto [code_budget, text_budget] = check_config("budget.toml", base + "gyrocompass_budget_s = 0.0\n");
  EXPECT_EQ(code_budget, 2);
  EXPECT_NE(text_budget.find("budget.toml:5: key 'estimator.gyrocompass_budget_s'"), std::string::npos) << text_budget;
  EXPECT_NE(text_budget.find("time budget > 0 s"), std::string::npos) << text_budget;
  const auto [code_static, text_static] = check_config("static.toml", base + "level_mode = \"static\"\n");
  EXPECT_EQ(code_static, 2);
  EXPECT_NE(text_static.find("static.toml:5: key 'estimator.level_mode'"), std::string::npos) << text_static;
}

namespace {

// One line of an example reader: its result word and, when ok, pitch, roll,
// heading and their 1-sigma (deg), then the state.
struct ExampleLine {
  int code = -1;
  std::string text;
  std::array<double, 6> angles_deg{};
  int state = -1;
};

ExampleLine run_example(const std::vector<std::string>& args, const fs::path& out) {
  ExampleLine l;
  l.code = run_to_exit(args, out);
  l.text = read_text(out);
  if (l.code == 0) {
    std::istringstream in(l.text);
    std::string word;
    in >> word;
    for (double& a : l.angles_deg) in >> a;
    in >> l.state;
  }
  return l;
}

}  // namespace

// Issue 18: the C example (the public header and reader library, as a user
// builds it against the package) and the pure-Python one (written from
// docs/snapshot-layout.md) against a live daemon, and against forged
// segments: another mode, a truncated copy, a copy with a heartbeat in the
// future and nobody holding its lock.
TEST(Rotahrsd, ExampleReadersReadTheLiveSegmentAndRefuseForgedOnes) {
  const fs::path dir = temp_dir("examples");
  const std::string name = "rotahrs-examples-" + std::to_string(::getpid());
  const rotahrs::test::ShmSegment segment(name);
  const fs::path cfg = dir / "ex.toml", log = dir / "log.txt";
  std::ofstream(cfg) << short_daemon_config((dir / "state").string(), "",
                                            "shm_name = \"" + name + "\"\ndds_enabled = false\n");
  const pid_t pid = spawn({ROTAHRSD_PATH, "--config", cfg.string()}, log);
  ASSERT_GT(pid, 0);
  const std::string py = std::string(SOURCE_DIR) + "/examples/snapshot_reader.py";
  const std::string me = ::getpwuid(::getuid())->pw_name;
  // Navigating: the state word is 2 (running) once the levelling is done.
  ExampleLine c;
  for (int i = 0; i < 300; ++i) {
    c = run_example({EXAMPLE_C_READER, name, me}, dir / "c.txt");
    if (c.code == 0 && c.state == 2 && c.angles_deg[3] < 90.0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(c.code, 0) << c.text << read_text(log);
  ASSERT_EQ(c.state, 2) << c.text;
  const ExampleLine p = run_example({PYTHON3, py, name, me}, dir / "py.txt");
  const ExampleLine c2 = run_example({EXAMPLE_C_READER, name, me}, dir / "c2.txt");
  ASSERT_EQ(p.code, 0) << p.text;
  ASSERT_EQ(c2.code, 0) << c2.text;
  // The same attitude (a static vehicle, error-free sensors), and both
  // within 3 sigma of the simulator's truth.
  const SimSettings truth;
  const double truth_deg[3] = {truth.pitch_deg, truth.roll_deg, truth.heading_deg};
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(p.angles_deg[a], c.angles_deg[a], 0.01) << "angle " << a << "\n" << p.text << c.text;
    EXPECT_NEAR(p.angles_deg[a], c2.angles_deg[a], 0.01) << "angle " << a;
    EXPECT_LE(std::abs(rotahrs::wrap_deg_180(p.angles_deg[a] - truth_deg[a])), 3.0 * p.angles_deg[3 + a]) << a;
  }

  // Forged segments, beside the live one: each reader refuses, saying why.
  const std::string live = read_text(fs::path("/dev/shm") / name);
  ASSERT_EQ(live.size(), 448u);
  struct Forgery {
    const char* suffix;
    std::string bytes;
    fs::perms mode;
    int expected;  // the read result: 3 not ours, 2 no writer
  };
  std::string future = live;
  const std::int64_t ahead_ns = 3'600'000'000'000;  // an hour ahead of this clock
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  const std::int64_t hb = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec + ahead_ns;
  std::memcpy(future.data() + 56, &hb, sizeof hb);
  const Forgery forgeries[] = {
      {"-open", live,
       fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_write | fs::perms::others_read |
           fs::perms::others_write | fs::perms::group_read,
       3},
      {"-short", live.substr(0, 200), fs::perms::owner_read | fs::perms::owner_write, 3},
      {"-future", future, fs::perms::owner_read | fs::perms::owner_write, 2},
  };
  for (const Forgery& f : forgeries) {
    const rotahrs::test::ShmSegment forged(name + f.suffix);
    const fs::path path = fs::path("/dev/shm") / forged.name();
    std::ofstream(path, std::ios::binary) << f.bytes;
    fs::permissions(path, f.mode);
    const ExampleLine fc = run_example({EXAMPLE_C_READER, forged.name(), me}, dir / "fc.txt");
    const ExampleLine fp = run_example({PYTHON3, py, forged.name(), me}, dir / "fp.txt");
    EXPECT_EQ(fc.code, f.expected) << f.suffix << ": " << fc.text;
    EXPECT_EQ(fp.code, f.expected) << f.suffix << ": " << fp.text;
    EXPECT_NE(fc.text.find(": "), std::string::npos) << "no reason: " << fc.text;
    EXPECT_NE(fp.text.find(": "), std::string::npos) << "no reason: " << fp.text;
  }
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(40)), 0) << read_text(log);
}
