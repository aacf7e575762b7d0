// Record and replay: an in-process simulated daemon run with the recorder on,
// then record::replay_log over its log. Truth: the live estimates recorded in
// the log and the daemon's own output counter.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "record/log_writer.hpp"
#include "record/replay.hpp"
#include "tests/daemon/daemon_test_config.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using rotahrs::testing::TempTree;

namespace {

struct RunResult {
  std::uint64_t outputs = 0, imu_samples = 0;
  std::vector<std::filesystem::path> files;
};

// Runs the daemon for run_s (bounded: gives up after 60 s) with the recorder on.
RunResult record_run(const TempTree& t, double run_s, const std::string& record_extra) {
  const std::string cfg_text = short_daemon_config((t.root() / "state").string(),
                                                   "[record]\nenabled = true\nprefix = \"" + (t.root() / "run").string() +
                                                       "\"\nmax_file_bytes = 262144\n" + record_extra);
  daemon::DaemonConfig cfg = daemon::parse_config(cfg_text + "", "test");
  cfg.daemon.run_for_s = run_s;
  daemon::Daemon d(cfg);
  EXPECT_EQ(d.start(), "");
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!d.finished() && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_TRUE(d.finished());
  d.request_stop("test");
  d.join();
  RunResult r;
  r.outputs = d.status().counters.outputs;
  r.imu_samples = d.status().counters.imu_samples;
  for (const auto& e : std::filesystem::directory_iterator(t.root()))
    if (e.path().extension() == ".rlog" && e.path().string().ends_with(".000000.rlog"))
      r.files = record::log_files(e.path().string().substr(0, e.path().string().size() - 12));
  return r;
}

}  // namespace

TEST(RecordReplay, DaemonRunReplaysBitIdenticallyAndCorruptionIsReportedAndSkipped) {
  TempTree t;
  const RunResult run = record_run(t, 6.0, "");
  ASSERT_GT(run.files.size(), 1u) << "expected rotation into several files";
  ASSERT_GT(run.outputs, 600u);  // 200 Hz for ~5 s of output

  record::LogReader reader(run.files);
  const record::ReplayResult r = record::replay_log(reader, std::nullopt);
  EXPECT_TRUE(r.settings_from_log);
  EXPECT_EQ(r.issue_count, 0u);
  EXPECT_EQ(r.recorder_losses, 0u);
  // The status counter is sampled before the last few estimator passes.
  EXPECT_GE(r.live_outputs, run.outputs) << "every estimate the daemon produced is in the log";
  EXPECT_LE(r.live_outputs, run.outputs + 20);
  EXPECT_EQ(r.compared, r.live_outputs);
  EXPECT_EQ(r.identical, r.live_outputs);
  EXPECT_EQ(r.mismatches, 0u);
  EXPECT_EQ(r.replayed_outputs, r.live_outputs);
  EXPECT_TRUE(r.clean());
  std::cout << "[ replay ] " << r.records << " records, " << r.identical << " of " << r.live_outputs
            << " estimates bit-identical\n";

  // Corrupt a copy of the second file in its middle: reported with file and
  // byte offset, and the replay goes on with the records after it.
  const std::filesystem::path copy = t.root() / "corrupt.000001.rlog";
  std::filesystem::copy_file(run.files[1], copy);
  const auto size = std::filesystem::file_size(copy);
  const std::uint64_t at = size / 2;
  {
    std::fstream f(copy, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(at));
    const char junk[8] = {'\xde', '\xad', '\xbe', '\xef', '\xde', '\xad', '\xbe', '\xef'};
    f.write(junk, sizeof junk);
  }
  std::vector<std::filesystem::path> bad = run.files;
  bad[1] = copy;
  record::LogReader bad_reader(bad);
  const record::ReplayResult rb = record::replay_log(bad_reader, std::nullopt);
  ASSERT_GE(rb.issue_count, 1u);
  EXPECT_EQ(rb.issues[0].file, copy.string());
  EXPECT_LE(rb.issues[0].offset, at + 8);
  EXPECT_GE(rb.issues[0].offset + record::kMaxRecordBytes, at);
  EXPECT_FALSE(rb.clean());
  // At most a couple of records were lost: the rest of the run is still there.
  EXPECT_GE(rb.records + 4, r.records);
  EXPECT_LT(rb.records, r.records);
}

TEST(RecordReplay, TinyRingDropsAndCountsButNeverBlocksTheEstimator) {
  TempTree t;
  const RunResult run = record_run(t, 3.0, "ring_capacity = 8\n");
  ASSERT_FALSE(run.files.empty());
  // The estimator ran at full rate although the recorder could not keep up.
  EXPECT_GT(run.imu_samples, 300u);
  record::LogReader reader(run.files);
  const record::ReplayResult r = record::replay_log(reader, std::nullopt);
  EXPECT_GT(r.recorder_losses, 0u) << "the losses are marked in the log";
  EXPECT_FALSE(r.clean());
}
