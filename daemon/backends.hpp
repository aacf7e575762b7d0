#pragma once
// The daemon's seams. Sensor and table backends behind small interfaces,
// chosen in the config: the simulated rig now, IIO / stepper / encoder
// hardware later (issue 6). Output sinks behind one interface: the log line
// now, the shared-memory snapshot and DDS later (issue 5).
#include <cstdint>
#include <optional>
#include <string>

#include "core/samples.hpp"
#include "estimator/navigator.hpp"
#include "motor/scheme.hpp"

namespace rotahrs::daemon {

struct PlanPair;
struct LoopStats;

// Runs on the IMU thread. wait_sample() blocks until the next sample (a
// data-ready interrupt, an IIO buffer read, or the simulator's period) and
// stamps it at the source, CLOCK_MONOTONIC ns. No allocation, no logging.
class ImuSource {
 public:
  virtual ~ImuSource() = default;
  enum class Result { kSample, kNone, kStop };  // kNone: woke without a sample (timeout, dropped)
  virtual Result wait_sample(ImuSample& out) = 0;
  virtual LoopStats& loop_stats() = 0;  // deadline misses of the source's own timing

  // What the source says of its device, for the status (any thread).
  struct Health {
    bool vanished = false;         // the device is gone (unbound, unplugged): no samples until it returns
    std::uint64_t reconnects = 0;  // times a vanished device was set up again
  };
  virtual Health health() const { return {}; }
  // The housekeeping thread's share, once a period: what must not run on
  // the IMU thread (allocation, sysfs writes, logging), such as setting a
  // device up again when it returns after vanishing.
  virtual void maintain() {}
};

// Runs on the motor thread, once per motor period: the commanded gimbal state
// for this tick, then the encoder angles latched now.
class TableDriver {
 public:
  virtual ~TableDriver() = default;
  virtual void command(const motor::GimbalState& cmd, std::int64_t t_ns) = 0;
  virtual bool read_encoders(EncoderSample& out) = 0;
  // The whole trajectory, whenever it changes: a simulator makes it its
  // truth; a stepper driver, which follows command(), may ignore it.
  virtual void plan_changed(const PlanPair& plan) { (void)plan; }
  // errno of the first output to the motor lines that failed (0: none; any
  // thread): the table no longer follows its commands (a removed chip).
  virtual int line_error() const { return 0; }
};

// What the daemon is doing, for the outputs (issue 5) and the status line.
enum class DaemonState : std::uint8_t {
  kStarting,
  kAligning,
  kNavigating,
  kDegradedRotationStopped,
  kDegradedImuStale,
  kParking,      // homing: on a park command, or at shutdown (flags.stopping)
  kParked,       // park command done: the table holds at home, the estimator runs in no-rotation mode
  kCalibrating,  // the installation calibration procedure runs on the table
  kStopped
};
const char* to_string(DaemonState s);

struct DaemonFlags {
  bool imu_stale = false;         // no IMU sample within imu.stale_timeout_s
  bool rotation_stopped = false;  // the table does not run the scheme (stall, recovery)
  bool stall = false;             // the encoders did not follow the command
  bool parked = false;            // the table is at home and holds
  bool realtime = true;           // every requested real-time privilege took effect
  bool memory_locked = true;
  bool stopping = false;      // a stop was requested: parking for shutdown, commands refused
  bool heading_set = false;   // the heading came from a set-heading command
  bool imu_vanished = false;  // the IMU device is gone (driver unbound, unplugged); imu_stale follows
  int motor_line_error = 0;   // errno of the first failed output to the motor lines; 0 = none
};

// The installation calibration against the running daemon (issue 3).
enum class CalibrationState : std::uint8_t { kNone, kRunning, kDone, kFailed };

// What the table is commanded to do, from the motor thread's latest period:
// the scheme's step and phase for the outputs (snapshot, `rotahrs watch`).
struct TableActivity {
  enum class Kind : std::uint8_t { kHolding, kScheme, kMoving };  // values as rotahrs_table_activity
  Kind kind = Kind::kHolding;
  std::uint32_t step_index = 0;  // scheme step being turned or dwelt after (kScheme)
  std::uint32_t step_count = 0;  // steps in one scheme cycle
  std::uint32_t cycles = 0;      // cycles completed since the scheme last started from home
  double step_phase = 0.0;       // 0..1 through the turn (kScheme) or move (kMoving); 1 while dwelling
};

// Samples written to each DDS topic (OutputSink::add_counters).
struct TopicCounts {
  std::uint64_t attitude = 0, ros_imu = 0, status = 0, imu_raw = 0, diagnostics = 0;
};

// NMEA epochs per outcome, summed over the transports (NmeaSink).
struct NmeaCounts {
  std::uint64_t sent = 0, dropped = 0, errors = 0;
};

struct DaemonCounters {
  std::uint64_t imu_ring_overflows = 0, encoder_ring_overflows = 0, output_ring_overflows = 0, event_ring_overflows = 0;
  std::uint64_t imu_deadline_misses = 0, motor_deadline_misses = 0, estimator_deadline_misses = 0;
  std::uint64_t stalls = 0, imu_stale_episodes = 0;
  std::uint64_t imu_reconnects = 0;  // a vanished IMU device set up again
  std::uint64_t imu_samples = 0, outputs = 0;
  std::uint64_t encoder_samples = 0;
  std::uint64_t commands_accepted = 0, commands_rejected = 0;
  std::uint64_t commands_dropped = 0;  // over a client's rate or the queue's bound: not answered
  TopicCounts dds_written;
  NmeaCounts nmea;
};

// Where the samples come from (data_source(), daemon/config.hpp); published
// as the snapshot's and DDS's `source` (ROTAHRS_SOURCE_*, value for value).
enum class DataSource : std::uint8_t { kSim, kHardware, kReplay };

struct DaemonStatus {
  DataSource source = DataSource::kSim;  // fixed at start; sim until told, never "hardware" by default
  DaemonState state = DaemonState::kStarting;
  DaemonFlags flags;
  DaemonCounters counters;
  NavOutput last;  // latest navigator record
  double uptime_s = 0.0;
  CalibrationState calibration = CalibrationState::kNone;
  double calibration_progress = 0.0;  // 0..1 through the table procedure
  std::string detail;                 // why the last command or calibration failed; empty when healthy
};

// Called on the (non-real-time) publisher thread for every record and on
// every state change; may block briefly, allocate or do I/O (DDS writes).
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual void on_output(const NavOutput& out, const DaemonStatus& status) = 0;
  // The earliest record time (NavOutput::t_ns) at which this sink will act on
  // a record (write it out) rather than only note it: the estimator wakes
  // housekeeping for such a record at once, and leaves the others for the
  // next period's drain. At 1 kHz records and a 50 Hz attitude topic that is
  // 950 wake-ups a second spared. It may only grow as records are seen (a
  // stale, earlier value makes a wake-up too many, never one too few);
  // 0, the default, wants every record at once.
  virtual std::int64_t next_record_due_ns() const { return 0; }
  virtual void on_state(const DaemonStatus& status) { (void)status; }
  // Once per housekeeping period (20 Hz), records or not: commands, timed outputs.
  virtual void on_tick(const DaemonStatus& status) { (void)status; }
  // Adds what the sink counts (samples written per topic) to the daemon's counters.
  virtual void add_counters(DaemonCounters& counters) const { (void)counters; }
};

// Sinks that are real-time safe (no allocation, no blocking: a seqlocked
// shared-memory snapshot) may instead run on the estimator thread, for the
// lowest latency.
class RealtimeSink {
 public:
  virtual ~RealtimeSink() = default;
  // table: the motor thread's latest activity, read as the record left the navigator.
  virtual void on_output(const NavOutput& out, const TableActivity& table) = 0;
  // On the housekeeping thread once per period (20 Hz): the daemon's status
  // for the next records, and liveness while no record comes (heartbeat).
  virtual void on_tick(const DaemonStatus& status) { (void)status; }
};

// The simulator's truth, where there is one: lets the daemon report its error.
class TruthSource {
 public:
  virtual ~TruthSource() = default;
  virtual Attitude vehicle_attitude(std::int64_t t_ns) const = 0;
};

}  // namespace rotahrs::daemon
