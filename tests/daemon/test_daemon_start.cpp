// What the daemon does with input from outside it at start and at run time
// (issue 12): a directory where the state file goes, rings larger than the
// memory, and text from the network on its way to the log.
#include <gtest/gtest.h>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "daemon/dds_sink.hpp"
#include "daemon/logging.hpp"
#include "daemon/state_file.hpp"
#include "tests/daemon/daemon_test_config.hpp"
#include "tests/support/isolation.hpp"
#include "tests/support/scratch_dir.hpp"

using namespace rotahrs::daemon;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const char* name) { return rotahrs::testing::scratch_dir(std::string("rotahrsd-start-") + name); }

// The default logger into a string while it lives, with the daemon's pattern; the previous one back after.
class CapturedLog {
 public:
  CapturedLog() : previous_(spdlog::default_logger()) {
    auto logger = std::make_shared<spdlog::logger>("capture", std::make_shared<spdlog::sinks::ostream_sink_mt>(out_));
    logger->set_pattern("%l %v");
    spdlog::set_default_logger(logger);
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  std::string text() const { return out_.str(); }

 private:
  std::ostringstream out_;
  std::shared_ptr<spdlog::logger> previous_;
};

}  // namespace

// Issue 12, defect 4: a directory at <state_dir>/rotahrsd.state.json aborted
// the start (an exception out of the stream reading it); now a start error naming it.
TEST(DaemonStart, ADirectoryAtTheStateFilePathIsAStartErrorNamingIt) {
  const fs::path dir = temp_dir("state-dir");
  fs::create_directories(dir / "rotahrsd.state.json");
  EXPECT_FALSE(read_state_file(dir.string()).has_value());
  Daemon d(parse_config(short_daemon_config(dir.string()), "state-dir"));
  EXPECT_EQ(d.start(), "state file " + (dir / "rotahrsd.state.json").string() +
                           " is a directory: remove it (the daemon writes the file there at exit)");
  EXPECT_EQ(state_file_problem(temp_dir("state-ok").string()), "");
}

// Issue 12, defect 4: the rings are checked against the memory before they are allocated.
TEST(DaemonStart, RingsAreCheckedAgainstTheMemoryBeforeAllocating) {
  DaemonConfig c = parse_config(
      "[rings]\nimu_capacity = 1048576\nencoder_capacity = 1048576\noutput_capacity = 1048576\nevent_capacity = "
      "1048576\n",
      "big");
  const std::string err = ring_memory_error(c, 64.0 * 1048576.0);
  EXPECT_EQ(err.rfind("the rings need ", 0), 0u) << err;
  for (const char* key : {"rings.imu_capacity 1048576 x ", "rings.encoder_capacity 1048576 x ",
                          "rings.output_capacity 1048576 x ", "rings.event_capacity 1048576 x 3 rings x "})
    EXPECT_NE(err.find(key), std::string::npos) << key << ": " << err;
  EXPECT_NE(err.find("more than half of the 64 MiB of memory available: lower the capacities"), std::string::npos)
      << err;
  EXPECT_EQ(ring_memory_error(parse_config("", "default"), 64.0 * 1048576.0), "") << "the defaults fit in 64 MiB";
  c = parse_config("[record]\nenabled = true\nring_capacity = 4194304\n", "record");
  EXPECT_NE(ring_memory_error(c, 1024.0 * 1048576.0).find("record.ring_capacity 4194304 x "), std::string::npos);
}

// Issue 12, defect 7: a command's client id (and a reason) reached the log
// unescaped: a "\n" forged a log line, "\x1b[" sent terminal escapes.
TEST(DaemonLog, ClientTextIsEscapedInTheCommandLogLine) {
  rotahrs::ipc::Command c;
  c.client_id = "evil\n2026-01-01 00:00:00.000 info state: navigating -> parked\x1b[2J\x7f\xff\\";
  c.request_id = 7;
  c.kind = rotahrs::ipc::CommandKind::kPark;
  std::string text;
  {
    CapturedLog log;
    log_command(c, {true, {}});
    log_command(c, {false, "reason with\r\nnew line and \x1b[31m"});
    text = log.text();
  }
  EXPECT_EQ(
      text,
      "info command park from 'evil\\n2026-01-01 00:00:00.000 info state: navigating -> parked\\x1b[2J\\x7f\\xff\\\\' "
      "(request 7) accepted\n"
      "warning command park from 'evil\\n2026-01-01 00:00:00.000 info state: navigating -> parked\\x1b[2J\\x7f"
      "\\xff\\\\' (request 7) rejected: reason with\\r\\nnew line and \\x1b[31m\n");
  EXPECT_EQ(log_safe("plain id-1.2_3 ok"), "plain id-1.2_3 ok");
  EXPECT_EQ(log_safe(std::string("a\0b\tc", 5)), "a\\x00b\\tc");
}

// Issue 12, defect 11: nothing kept a second daemon (another snapshot name,
// the same state directory) from overwriting the live one's state file. The
// first holds an exclusive flock on <state_dir>/rotahrsd.lock; the second's
// start is refused naming the directory and the first one's PID.
TEST(DaemonStart, ASecondDaemonOnTheSameStateDirectoryIsRefusedNamingItAndThePid) {
  const fs::path dir = temp_dir("lock");
  {
    Daemon first(parse_config(short_daemon_config(dir.string()), "first"));
    ASSERT_EQ(first.start(), "");
    const rotahrs::test::ShmSegment other("rotahrs-test-other-" + std::to_string(::getpid()));  // if it got that far
    Daemon second(parse_config(
        short_daemon_config(dir.string(), "", "shm_name = \"" + other.name() + "\"\ndds_enabled = false\n"), "second"));
    EXPECT_EQ(second.start(), "state directory " + dir.string() + " is in use by another rotahrsd (PID " +
                                  std::to_string(::getpid()) + ", lock " + (dir / "rotahrsd.lock").string() +
                                  "); give each daemon its own daemon.state_dir");
    first.request_stop("test");
    EXPECT_EQ(first.join(), 0);
  }
  // Once the first is gone, the directory is free again.
  Daemon third(parse_config(short_daemon_config(dir.string()), "third"));
  EXPECT_EQ(third.start(), "");
  third.request_stop("test");
  EXPECT_EQ(third.join(), 0);
}

// Issue 12, defect 13: temporaries that interrupted atomic writes left of the
// state file and the calibration file are removed when the daemon starts;
// other files in the folder are not touched.
TEST(DaemonStart, TemporariesLeftByInterruptedWritesAreRemovedAtStart) {
  const fs::path dir = temp_dir("temporaries");
  const fs::path stale_state = dir / ".rotahrsd.state.json.a1B2c3", stale_cal = dir / ".calibration.toml.Zz9Yy8";
  const fs::path other = dir / ".unrelated.txt.a1B2c3";
  for (const fs::path& p : {stale_state, stale_cal, other}) std::ofstream(p) << "half written";
  Daemon d(parse_config(short_daemon_config(dir.string()), "temporaries"));
  ASSERT_EQ(d.start(), "");
  EXPECT_FALSE(fs::exists(stale_state));
  EXPECT_FALSE(fs::exists(stale_cal));
  EXPECT_TRUE(fs::exists(other));
  d.request_stop("test");
  EXPECT_EQ(d.join(), 0);
}
