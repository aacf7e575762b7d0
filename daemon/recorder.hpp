#pragma once
// The daemon's recorder: everything the estimator consumes, in the order it
// consumes it (estimator-step records, encoder and IMU samples), what it
// produced (NavOutput) and, from the housekeeping thread, state changes and
// commands, into a record::LogWriter (docs/hardware.md, "Record log").
//
// The real-time side only pushes into a fixed SPSC ring: a full ring drops
// the record and counts it, never waits. The recorder's own (non-real-time)
// thread drains the rings into the writer, which buffers, rotates by size
// and does the file I/O. Dropped records are marked in the log (a
// state-change record with code record::kRecorderLossCode) so that a replay
// knows it cannot match.
#include <atomic>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "daemon/config.hpp"
#include "daemon/rings.hpp"
#include "record/log_format.hpp"

namespace rotahrs::record {
class LogWriter;
}

namespace rotahrs::daemon {

// <prefix>-<UTC yyyymmdd-hhmmss>[-n]: a fresh set per run (the writer never
// overwrites). prefix "" = <state_dir>/rotahrsd.
std::filesystem::path recording_prefix(const RecordSettings& s, const std::string& state_dir);

class Recorder {
 public:
  // Creates the first file and writes the navigator settings (t_ns = the
  // daemon's time zero t0_ns) and a "start" state change. Throws
  // record::LogError naming the file.
  Recorder(const RecordSettings& s, const std::filesystem::path& prefix, const NavigatorSettings& nav,
           std::int64_t t0_ns);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void start();
  // Drains both rings, closes the files, joins the thread. After the
  // producers have stopped.
  void stop();

  // Estimator thread only (single producer). Real-time safe: the record is
  // copied into a preallocated slot of a plain struct (no variant, no text).
  void push(const ImuSample& s) {
    slot_.type = record::RecordType::kImu;
    slot_.imu = s;
    rt_ring_.push(slot_);
  }
  void push(const EncoderSample& e) {
    slot_.type = record::RecordType::kEncoder;
    slot_.encoder = e;
    rt_ring_.push(slot_);
  }
  void push(const NavOutput& o) {
    slot_.type = record::RecordType::kNavOutput;
    slot_.output = o;
    rt_ring_.push(slot_);
  }
  void push(const record::EstimatorStepRecord& st) {
    slot_.type = record::RecordType::kEstimatorStep;
    slot_.step = st;
    rt_ring_.push(slot_);
  }
  void push(const record::NavRequestRecord& q) {
    slot_.type = record::RecordType::kNavRequest;
    slot_.request = q;
    rt_ring_.push(slot_);
  }
  // Non-real-time threads (housekeeping): state changes, commands. Takes a lock.
  void push_event(record::Record r);

  std::uint64_t overflows() const { return rt_ring_.overflows(); }
  // Bytes per element of the real-time ring (record.ring_capacity of them), for the memory check at start.
  static std::size_t ring_element_bytes();
  std::uint64_t written() const { return written_.load(std::memory_order_relaxed); }
  bool failed() const { return failed_.load(); }
  const std::filesystem::path& prefix() const { return prefix_; }

 private:
  struct RtRecord {  // trivially copyable: what the real-time side hands over
    record::RecordType type = record::RecordType::kImu;
    record::EstimatorStepRecord step;
    record::NavRequestRecord request;
    ImuSample imu;
    EncoderSample encoder;
    NavOutput output;
  };
  void run();
  void drain();
  void write(const record::Record& r);

  std::filesystem::path prefix_;
  std::unique_ptr<record::LogWriter> writer_;
  Ring<RtRecord> rt_ring_;
  RtRecord slot_;  // the estimator thread's staging slot (only the field of `type` is meaningful)
  std::mutex events_mutex_;
  std::deque<record::Record> events_;
  std::atomic<bool> stop_{false}, failed_{false};
  std::atomic<std::uint64_t> written_{0};
  std::uint64_t overflows_marked_ = 0;
  std::int64_t last_t_ns_ = 0;
  std::thread thread_;
};

// The estimator thread's side for one pass: the pass's step record goes in
// before its first input (or alone when only the table status changed),
// then each input as consumed and each output as produced. A no-op without
// a recorder.
class PassRecorder {
 public:
  PassRecorder(Recorder* r, std::int64_t t_ns, const TableStatus& table, bool table_changed)
      : r_(r), t_ns_(t_ns), table_(table) {
    if (table_changed) mark();
  }
  // Returns true so that it chains after a ring pop.
  template <typename Sample>
  bool consumed(const Sample& s) {
    if (r_ != nullptr) {
      mark();
      r_->push(s);
      ++pushed_;
    }
    return true;
  }
  void produced(const NavOutput& out) {
    if (r_ != nullptr) {
      r_->push(out);
      ++pushed_;
    }
  }
  std::uint64_t pushed() const { return pushed_; }  // records handed to the recorder in this pass

 private:
  void mark() {
    if (r_ == nullptr || marked_) return;
    marked_ = true;
    r_->push(record::EstimatorStepRecord{t_ns_, table_});
    ++pushed_;
  }
  Recorder* r_;
  std::int64_t t_ns_;
  TableStatus table_;
  bool marked_ = false;
  std::uint64_t pushed_ = 0;
};

}  // namespace rotahrs::daemon
