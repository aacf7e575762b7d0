#pragma once
// Backends "replay": a record log (from the daemon's recorder) played in real
// time with its original pacing, so that everything downstream (estimator,
// shared memory, DDS) runs as live. The log is loaded whole before the
// threads start (the real-time threads never read files); recorded times are
// shifted so that the log's time zero (its nav-settings record, written at
// the recording daemon's t0) is this daemon's t0: the rotary scheme then runs
// in the same phase as the recorded table.
//
// Not the bit-identical path: the recorded passes are re-cut by this
// daemon's own loops. `rotahrs replay` is the bit-identical offline check.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "daemon/rt.hpp"

namespace rotahrs::daemon {

struct ReplayLog {
  std::vector<ImuSample> imu;          // shifted to this daemon's clock
  std::vector<EncoderSample> encoder;  // shifted
  std::uint64_t issues = 0;            // corrupt spans skipped while loading (logged)
};
// Loads `path` (a prefix or one .rlog file) and shifts its times so that its
// time zero falls on t0_ns. Throws std::runtime_error naming the file.
std::shared_ptr<const ReplayLog> load_replay_log(const std::string& path, std::int64_t t0_ns);

class ReplayImu : public ImuSource {
 public:
  explicit ReplayImu(std::shared_ptr<const ReplayLog> log) : log_(std::move(log)) {}
  // Sleeps until the next recorded sample's (shifted) time; after the last
  // one, kNone every 10 ms: the IMU goes stale, as a silent sensor would.
  Result wait_sample(ImuSample& out) override;
  LoopStats& loop_stats() override { return stats_; }

 private:
  std::shared_ptr<const ReplayLog> log_;
  std::size_t next_ = 0;
  LoopStats stats_;
};

class ReplayTable : public TableDriver {
 public:
  // divergence_deg: when the command leaves the recorded angles by more than
  // this (a park or a calibration the recording did not have), the table
  // follows the commands from then on, like an ideal table, so that the
  // daemon can still park and stop.
  ReplayTable(std::shared_ptr<const ReplayLog> log, double divergence_deg)
      : log_(std::move(log)), divergence_deg_(divergence_deg) {}
  void command(const motor::GimbalState& cmd, std::int64_t t_ns) override;
  // The oldest recorded encoder sample not after now that was not handed
  // out yet (none is skipped); false when none is due.
  bool read_encoders(EncoderSample& out) override;

 private:
  std::shared_ptr<const ReplayLog> log_;
  double divergence_deg_;
  std::size_t next_ = 0;
  bool following_commands_ = false;
  TableAngles commanded_;
  bool have_recorded_ = false;
  EncoderSample last_recorded_;
};

}  // namespace rotahrs::daemon
