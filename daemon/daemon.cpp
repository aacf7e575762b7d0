#include "daemon/daemon.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>

#include <spdlog/spdlog.h>

#include "daemon/backend_factory.hpp"
#include "daemon/calibration_job.hpp"
#include "daemon/command_job.hpp"
#include "daemon/estimator_requests.hpp"
#include "daemon/log_sink.hpp"
#include "daemon/logging.hpp"
#include "daemon/motor_control.hpp"
#include "daemon/publishing.hpp"
#include "daemon/recorder.hpp"
#include "daemon/sim_backends.hpp"
#include "daemon/state_file.hpp"
#include "daemon/systemd_notify.hpp"
#include "estimator/estimator_step.hpp"
#include "record/log_writer.hpp"
#include "record/replay.hpp"
#include "storage/atomic_file.hpp"
#include "storage/calibration_file.hpp"

namespace rotahrs::daemon {
namespace {

constexpr std::int64_t kStartLeadNs = 20'000'000;  // loops start this far after construction
constexpr auto kHousekeepingPeriod = std::chrono::milliseconds(50);

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
}

std::string resolve_state_dir(const DaemonSettings& s) {
  if (!s.state_dir.empty()) return s.state_dir;
  if (const char* d = std::getenv("STATE_DIRECTORY"); d != nullptr && *d != '\0') return d;
  return "/var/lib/rotahrsd";
}

// Bytes of memory the daemon may still take: MemAvailable (or the physical
// memory), at most what RLIMIT_AS leaves beyond the address space in use.
double memory_available_bytes() {
  double avail = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
  if (std::ifstream in("/proc/meminfo"); in) {
    for (std::string name; in >> name;) {
      double kib = 0.0;
      in >> kib;
      if (name == "MemAvailable:") {
        avail = kib * 1024.0;
        break;
      }
      in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    }
  }
  if (rlimit rl{}; getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    double used = 0.0;
    if (std::ifstream statm("/proc/self/statm"); statm) statm >> used;
    used *= static_cast<double>(sysconf(_SC_PAGESIZE));
    avail = std::min(avail, std::max(0.0, static_cast<double>(rl.rlim_cur) - used));
  }
  return avail;
}

// One daemon per state directory: an exclusive flock on <dir>/rotahrsd.lock,
// held while the daemon lives (the kernel drops it when the process ends),
// the holder's PID in the file. Returns the descriptor, or -1 and why.
int lock_state_dir(const std::string& dir, std::string& error) {
  const std::string path = dir + "/rotahrsd.lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) {
    error = "cannot open the lock file " + path + ": " + std::strerror(errno);
    return -1;
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[32] = {};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    ::close(fd);
    std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "unknown";
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    error = err == EWOULDBLOCK ? "state directory " + dir + " is in use by another rotahrsd (PID " + log_safe(pid) +
                                     ", lock " + path + "); give each daemon its own daemon.state_dir"
                               : "cannot lock " + path + ": " + std::strerror(err);
    return -1;
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size()))
    spdlog::warn("lock file {}: cannot write the PID: {}", path, std::strerror(errno));
  return fd;
}

}  // namespace

std::string ring_memory_error(const DaemonConfig& c, double available_bytes) {
  struct Part {
    const char* key;
    std::int64_t capacity;
    std::size_t count, bytes;  // rings of this capacity, bytes per element
  };
  std::vector<Part> parts{{"rings.imu_capacity", c.rings.imu_capacity, 1, sizeof(ImuSample)},
                          {"rings.encoder_capacity", c.rings.encoder_capacity, 1, sizeof(EncoderSample)},
                          {"rings.output_capacity", c.rings.output_capacity, 1, sizeof(NavOutput)},
                          {"rings.event_capacity", c.rings.event_capacity, 3, sizeof(Event)}};
  if (c.record.enabled)
    parts.push_back({"record.ring_capacity", c.record.ring_capacity, 1, Recorder::ring_element_bytes()});
  double total = 0.0;
  std::ostringstream what;
  for (const Part& p : parts) {
    const double b = static_cast<double>(p.count) * static_cast<double>(p.capacity + 1) * static_cast<double>(p.bytes);
    total += b;
    what << (what.tellp() > 0 ? ", " : "") << p.key << ' ' << p.capacity << (p.count > 1 ? " x 3 rings" : "") << " x "
         << p.bytes << " B";
  }
  if (total <= 0.5 * available_bytes) return {};
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(0);
  o << "the rings need " << total / 1048576.0 << " MiB (" << what.str() << "), more than half of the "
    << available_bytes / 1048576.0 << " MiB of memory available: lower the capacities";
  return o.str();
}

struct Daemon::Impl {
  explicit Impl(const DaemonConfig& c)
      : t0_ns(monotonic_ns() + kStartLeadNs),
        seq(rotary_scheme(c.motor)),
        world(make_sim_world(c, seq, t0_ns)),
        backends(make_backends(c, world.get(), t0_ns)),
        imu_ring(static_cast<std::size_t>(c.rings.imu_capacity)),
        encoder_ring(static_cast<std::size_t>(c.rings.encoder_capacity)),
        output_ring(static_cast<std::size_t>(c.rings.output_capacity)),
        imu_events(static_cast<std::size_t>(c.rings.event_capacity)),
        motor_events(static_cast<std::size_t>(c.rings.event_capacity)),
        estimator_events(static_cast<std::size_t>(c.rings.event_capacity)),
        motor(c.motor, c.estimator.nav.encoder_delay_s, seq, *backends.table, encoder_ring, motor_events, t0_ns),
        estimator_requests(16),
        calibration(c.calibration),
        cpu_start_s(cpu_seconds()) {
    motor.set_calibration(calibration.plan, c.calibration.settle_s);
  }

  std::int64_t t0_ns;
  motor::Sequencer seq;             // motor.scheme
  std::unique_ptr<SimWorld> world;  // the simulator's truth; only when a backend is simulated
  Backends backends;                // imu.backend, motor.backend
  ImuSource& imu_source() { return *backends.imu; }
  const TruthSource* truth() const { return backends.simulated ? world.get() : nullptr; }
  std::unique_ptr<Recorder> recorder;  // record.enabled

  Ring<ImuSample> imu_ring;
  Ring<EncoderSample> encoder_ring;
  Ring<NavOutput> output_ring;
  Ring<Event> imu_events, motor_events, estimator_events;
  MotorController motor;

  LoopStats motor_loop, estimator_loop;
  LatencyHistogram latency;       // estimator: IMU stamp -> real-time sinks
  LatencyHistogram sink_latency;  // housekeeping (Publisher): IMU stamp -> OutputSinks
  // Estimator -> housekeeping.
  std::atomic<NavState> nav_state{NavState::kWaiting};
  std::atomic<bool> imu_stale{false};
  std::atomic<std::uint64_t> imu_samples{0}, outputs{0}, stale_episodes{0};
  std::atomic<bool> realtime_ok{true}, memory_locked{true};
  std::atomic<std::uint64_t> encoder_samples{0};
  // Housekeeping -> estimator (commands), estimator -> housekeeping (calibration dwells).
  Ring<EstimatorRequest> estimator_requests;
  CalibrationHandoff calibration;
  // IMU and motor threads -> estimator thread: a sample is in imu_ring or
  // encoder_ring. The motor's too: an IMU sample is held until the encoder
  // angle after it, which comes with the next motor tick.
  WakeSignal samples_ready;
  // The navigator holds IMU samples for an encoder sample: only then does
  // the motor thread's push wake the estimator (a sample taken along the
  // commanded profile at once waits for none; at 1 kHz against an IMU
  // 100 ppm off, two wake-ups a sample took 3.5 % of a core, one 1.6 %).
  std::atomic<bool> encoder_awaited{true};
  // The newest IMU sample's stamp (ns; -1 before the first), which the motor
  // loop keeps its deadlines just after (motor.follow_imu).
  std::atomic<std::int64_t> imu_latest_t_ns{-1};
  // Estimator -> housekeeping: records in output_ring. The OutputSinks (DDS,
  // NMEA) get the records they publish as they come, not at the next
  // housekeeping period; records_due_ns (Publisher) says which those are.
  WakeSignal outputs_ready;
  std::atomic<std::int64_t> records_due_ns{0};

  double cpu_start_s;
  TruthError truth_error;  // housekeeping writes (Publisher)
};

Daemon::Daemon(DaemonConfig cfg) : cfg_(std::move(cfg)), state_dir_(resolve_state_dir(cfg_.daemon)) {}

Daemon::~Daemon() {
  if (!threads_.empty()) {
    request_stop("destructor");
    join();
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void Daemon::add_sink(std::unique_ptr<OutputSink> sink) { sinks_.push_back(std::move(sink)); }

std::string Daemon::calibration_path() const {
  return cfg_.estimator.calibration_file.empty() ? state_dir_ + "/calibration.toml" : cfg_.estimator.calibration_file;
}
void Daemon::add_realtime_sink(std::unique_ptr<RealtimeSink> sink) { rt_sinks_.push_back(std::move(sink)); }

std::string Daemon::start() {
  // Backends and rings are allocated here, before any loop runs; the rings
  // only if they fit (a refusal naming the keys, not bad_alloc or the OOM killer).
  if (std::string err = ring_memory_error(cfg_, memory_available_bytes()); !err.empty()) return err;
  // The state directory first, locked: a second daemon on it stops here, before it opens any device.
  if (std::error_code ec; !std::filesystem::create_directories(state_dir_, ec) && ec)
    return "cannot create state directory " + state_dir_ + ": " + ec.message();
  if (lock_fd_ < 0) {
    std::string err;
    lock_fd_ = lock_state_dir(state_dir_, err);
    if (lock_fd_ < 0) return err;
  }
  if (std::string err = state_file_problem(state_dir_); !err.empty()) return err;
  // What interrupted atomic writes (a crash, a power cut) left of the files
  // this daemon replaces: the state file and the calibration file.
  try {
    const std::filesystem::path state = state_file_path(state_dir_), cal = calibration_path();
    std::size_t removed = 0;
    for (const std::filesystem::path& p : {state, cal})
      removed += storage::remove_stale_temporaries(p.parent_path(), p.filename().string());
    if (removed > 0) spdlog::info("removed {} temporary file(s) left by interrupted writes", removed);
  } catch (const std::exception& e) {
    spdlog::warn("leftover temporary files not removed: {}", e.what());
  }
  try {
    impl_ = std::make_unique<Impl>(cfg_);
  } catch (const std::exception& e) {  // a backend that cannot start: names the device or file at fault
    return e.what();
  }
  sinks_.push_back(std::make_unique<LogLineSink>(cfg_.daemon.status_interval_s, impl_->truth()));
  if (cfg_.daemon.lock_memory) {
    if (const std::string w = lock_memory(); !w.empty()) {
      spdlog::warn("{}", w);
      impl_->memory_locked = false;
    }
  }
  // The installation calibration: required if configured, else used if there.
  const std::string cal_path = calibration_path();
  if (std::error_code ec; !cfg_.estimator.calibration_file.empty() || std::filesystem::exists(cal_path, ec)) {
    try {
      const storage::CalibrationRecord rec = storage::load_calibration(cal_path);
      cfg_.estimator.nav.ahrs.C_b_r = rec.result.C_b_r;
      spdlog::info("installation calibration {} ({}): {}", cal_path, rec.created_utc, rec.result.verdict);
    } catch (const std::exception& e) {
      return "installation calibration file " + cal_path + ": " + e.what();
    }
  }
  if (const auto prev = read_state_file(state_dir_))
    spdlog::info("previous run: {} ({}), parked {}, table {:.1f} {:.1f} deg, uptime {:.0f} s", prev->state,
                 prev->reason, prev->parked, prev->outer_z_deg, prev->inner_y_deg, prev->uptime_s);
  if (cfg_.record.enabled) {
    try {
      impl_->recorder = std::make_unique<Recorder>(cfg_.record, recording_prefix(cfg_.record, state_dir_),
                                                   navigator_settings(cfg_), impl_->t0_ns);
    } catch (const record::LogError& e) {
      return std::string("record: ") + e.what();
    }
    impl_->recorder->start();
    spdlog::info("recording to {}.*.rlog", impl_->recorder->prefix().string());
  }
  if (cfg_.estimator.level_mode == LevelMode::kCycle) impl_->motor.request_run();  // level while rotating
  threads_.emplace_back(&Daemon::housekeeping_thread, this);
  threads_.emplace_back(&Daemon::estimator_thread, this);
  threads_.emplace_back(&Daemon::motor_thread, this);
  threads_.emplace_back(&Daemon::imu_thread, this);
  return {};
}

void Daemon::request_stop(const char* reason) {
  bool expected = false;
  if (stop_requested_.compare_exchange_strong(expected, true)) stop_reason_.store(reason);
}

int Daemon::join() {
  for (auto& t : threads_) t.join();
  threads_.clear();
  if (impl_ && impl_->recorder) impl_->recorder->stop();  // after its producers
  return exit_code_;
}

namespace {
void report_setup(const char* name, const std::string& warnings, std::atomic<bool>& ok) {
  if (warnings.empty()) return;
  ok.store(false);
  spdlog::warn("{} thread: {}", name, warnings);  // before its loop: allowed to log
}

// The estimator's timing in the terms of a periodic loop: its lateness is
// the wake-up's, from the latest push; a miss is a wake-up more than an
// IMU period after it (a sample then waited while the next one came).
void note_wakeup(LoopStats& stats, std::int64_t late_ns, std::int64_t imu_period_ns) {
  if (late_ns > stats.max_late_ns.load(std::memory_order_relaxed))
    stats.max_late_ns.store(late_ns, std::memory_order_relaxed);
  if (late_ns > imu_period_ns) stats.deadline_misses.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void Daemon::imu_thread() {
  Impl& m = *impl_;
  report_setup(
      "imu",
      setup_thread("rotahrs-imu", cfg_.imu.thread, static_cast<std::size_t>(cfg_.daemon.prefault_stack_kib) * 1024),
      m.realtime_ok);
  ImuSample s;
  while (!stop_threads_.load(std::memory_order_relaxed)) {
    const ImuSource::Result r = m.imu_source().wait_sample(s);
    if (r == ImuSource::Result::kStop) break;
    if (r != ImuSource::Result::kSample) continue;
    m.imu_ring.push(s);
    m.imu_latest_t_ns.store(s.t_ns, std::memory_order_relaxed);
    m.samples_ready.notify();  // a full ring too: the estimator is behind, all the more reason to wake it
  }
}

void Daemon::motor_thread() {
  Impl& m = *impl_;
  report_setup(
      "motor",
      setup_thread("rotahrs-motor", cfg_.motor.thread, static_cast<std::size_t>(cfg_.daemon.prefault_stack_kib) * 1024),
      m.realtime_ok);
  const std::int64_t period_ns = std::llround(1e9 / cfg_.motor.rate_hz);
  PeriodicLoop loop(m.t0_ns, period_ns, m.motor_loop);
  // Deadlines just before the IMU's samples, whose clock may be its own:
  // the encoder sample a sample's table angle needs is then there when the
  // estimator wakes for it, not up to a period later, and an angle that
  // little past the newest encoder sample is exact whatever the table did
  // (Navigator::just_past_ns: 83 us at 90 deg/s with a 0.03 deg count).
  constexpr std::int64_t kFollowLeadNs = 10'000;
  PhaseLock follow(period_ns, std::llround(1e9 / cfg_.imu.rate_hz),
                   std::llround(cfg_.estimator.nav.encoder_delay_s * 1e9) - kFollowLeadNs);
  const bool following = cfg_.motor.follow_imu && follow.on();
  while (!stop_threads_.load(std::memory_order_relaxed)) {
    const std::int64_t deadline_ns = loop.wait();
    m.motor.tick(deadline_ns);
    // Against the estimator's store of the flag and its look at the ring: one of the two sees the other.
    std::atomic_thread_fence(std::memory_order_seq_cst);
    if (m.encoder_awaited.load(std::memory_order_relaxed)) m.samples_ready.notify();
    if (following)
      loop.shift(follow.shift_ns(deadline_ns, m.imu_latest_t_ns.load(std::memory_order_relaxed), monotonic_ns()));
  }
}

void Daemon::estimator_thread() {
  Impl& m = *impl_;
  report_setup("estimator",
               setup_thread("rotahrs-est", cfg_.estimator.thread,
                            static_cast<std::size_t>(cfg_.daemon.prefault_stack_kib) * 1024),
               m.realtime_ok);
  Navigator nav(navigator_settings(cfg_));
  // Woken by the IMU and motor threads' pushes, so a sample is processed a
  // kernel wake-up after it can be, not at a timer of our own; the bounded wait
  // keeps requests and the stale detection going when no sample comes.
  const std::int64_t wait_bound_ns = std::llround(1e9 / cfg_.estimator.poll_rate_hz);
  const std::int64_t imu_period_ns = std::llround(1e9 / cfg_.imu.rate_hz);
  const auto stale_ns = static_cast<std::int64_t>(cfg_.imu.stale_timeout_s * 1e9);
  std::int64_t last_arrival_ns = m.t0_ns;
  bool stale = false;
  DwellCollector dwells;
  TableAngles table_now;   // latest encoder angles (the table holds still while a dwell is averaged)
  TableStatus last_table;  // what the previous pass told the navigator
  const double imu_dt_s = 1.0 / cfg_.imu.rate_hz;
  bool encoder_arrived = false;  // an encoder sample the held IMU samples wait for came before the flag was up
  while (!stop_threads_.load(std::memory_order_relaxed)) {
    const std::int64_t notified_ns = encoder_arrived ? -1 : m.samples_ready.wait(wait_bound_ns);
    const std::int64_t now_ns = monotonic_ns();
    if (notified_ns >= 0) note_wakeup(m.estimator_loop, now_ns - notified_ns, imu_period_ns);
    m.estimator_loop.iterations.fetch_add(1, std::memory_order_relaxed);
    for (EstimatorRequest r; m.estimator_requests.pop(r);) {
      r.t_ns = now_ns;
      // Validated before it was queued (commands) or made so (calibration),
      // so a refusal here is unexpected: housekeeping logs the navigator's
      // reason (a static string), with the request kind.
      if (const char* why = record::apply_nav_request(nav, r))
        m.estimator_events.push(Event{now_ns, Event::Level::kError, why, static_cast<double>(r.kind), 0.0});
      // Recorded where it happened, between passes, so a replay applies it there too.
      if (m.recorder) m.recorder->push(r);
    }
    dwells.follow(m.motor.calibration_start_s());
    // The Navigator calls go through estimator_step(), as in `rotahrs replay`;
    // the recorder gets every input in the order consumed.
    const TableStatus table{m.motor.rotation_active(), m.motor.activity().cycles, m.motor.commanded_segment(now_ns)};
    const bool table_changed = table != last_table;
    last_table = table;
    PassRecorder rec(m.recorder.get(), now_ns, table, table_changed);
    bool produced_due = false;  // a record an OutputSink publishes: wake housekeeping
    estimator_step(
        nav, table,
        [&](EncoderSample& e) {
          if (!m.encoder_ring.pop(e)) return false;
          table_now = e.angles;
          m.encoder_samples.fetch_add(1, std::memory_order_relaxed);
          return rec.consumed(e);
        },
        [&](ImuSample& s) { return m.imu_ring.pop(s) && rec.consumed(s); },
        [&](const ImuSample& s, bool accepted) {
          // Only a usable sample keeps the IMU fresh: a burst of rejected ones is as bad as none.
          if (accepted) last_arrival_ns = now_ns;
          m.imu_samples.fetch_add(1, std::memory_order_relaxed);
          const double t_s = static_cast<double>(s.t_ns - m.t0_ns) * 1e-9;
          if (accepted) dwells.add(s, t_s, imu_dt_s, table_now, m.calibration);
        },
        [&](const NavOutput& out) {
          const TableActivity activity = m.motor.activity();
          for (auto& sink : rt_sinks_) sink->on_output(out, activity);
          // After the real-time sinks: what a snapshot reader sees, not just the navigator's result.
          m.latency.add(monotonic_ns() - out.t_ns);
          m.output_ring.push(out);
          m.outputs.fetch_add(1, std::memory_order_relaxed);
          produced_due = produced_due || out.t_ns >= m.records_due_ns.load(std::memory_order_relaxed);
          rec.produced(out);
        });
    if (produced_due) m.outputs_ready.notify();  // once a pass: one wake-up for a burst of records
    const bool stale_now = now_ns - last_arrival_ns > stale_ns;
    if (stale_now != stale) {
      stale = stale_now;
      if (stale) m.stale_episodes.fetch_add(1, std::memory_order_relaxed);
      m.estimator_events.push(Event{now_ns, stale ? Event::Level::kWarn : Event::Level::kInfo,
                                    stale ? "IMU stale: no sample within the timeout (s)" : "IMU samples again (s)",
                                    cfg_.imu.stale_timeout_s, static_cast<double>(now_ns - last_arrival_ns) * 1e-9});
    }
    m.imu_stale.store(stale, std::memory_order_relaxed);
    m.nav_state.store(nav.state(), std::memory_order_relaxed);
    const bool awaiting = nav.pending_samples() > 0;
    m.encoder_awaited.store(awaiting, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_seq_cst);
    encoder_arrived = awaiting && !m.encoder_ring.empty();
  }
}

void Daemon::read_realtime_status(DaemonStatus& st) const {
  Impl& m = *impl_;
  st.flags.imu_stale = m.imu_stale.load();
  const ImuSource::Health imu = m.imu_source().health();
  st.flags.imu_vanished = imu.vanished;
  st.flags.motor_line_error = m.backends.table->line_error();
  st.flags.rotation_stopped = m.motor.rotation_stopped();
  st.flags.stall = m.motor.stalled();
  st.flags.parked = m.motor.parked();
  st.flags.realtime = m.realtime_ok.load();
  st.flags.memory_locked = m.memory_locked.load();
  DaemonCounters& c = st.counters;
  c.imu_ring_overflows = m.imu_ring.overflows();
  c.encoder_ring_overflows = m.encoder_ring.overflows();
  c.output_ring_overflows = m.output_ring.overflows();
  c.event_ring_overflows = m.imu_events.overflows() + m.motor_events.overflows() + m.estimator_events.overflows();
  c.imu_deadline_misses = m.imu_source().loop_stats().deadline_misses.load();
  c.motor_deadline_misses = m.motor_loop.deadline_misses.load();
  c.estimator_deadline_misses = m.estimator_loop.deadline_misses.load();
  c.stalls = m.motor.stalls();
  c.imu_stale_episodes = m.stale_episodes.load();
  c.imu_reconnects = imu.reconnects;
  c.imu_samples = m.imu_samples.load();
  c.outputs = m.outputs.load();
  c.encoder_samples = m.encoder_samples.load();
}

void Daemon::set_status(const DaemonStatus& st, const std::optional<Transition>& transition) {
  const std::lock_guard<std::mutex> lock(status_mutex_);
  if (transition) transitions_.push_back(*transition);
  status_ = st;
}

void Daemon::housekeeping_thread() {
  Impl& m = *impl_;
  pthread_setname_np(pthread_self(), "rotahrs-hk");
  SystemdNotifier systemd;
  Lifecycle lifecycle(cfg_.daemon.shutdown_bound_s);
  Publisher publisher(m.output_ring, sinks_, rt_sinks_, m.truth(), m.truth_error, m.sink_latency, m.records_due_ns);
  CalibrationJob calibration(cfg_, calibration_path(), m.motor, m.calibration, m.estimator_requests);
  CommandJob commands(commands_, m.motor, m.estimator_requests, calibration);
  DaemonStatus st;
  st.source = data_source(cfg_);
  bool motor_line_error_logged = false;
  systemd.ready(lifecycle.state());
  spdlog::info("state: {} (config {}, state dir {})", to_string(lifecycle.state()), cfg_.source, state_dir_);

  for (auto next = std::chrono::steady_clock::now(); lifecycle.state() != DaemonState::kStopped;
       next += kHousekeepingPeriod) {
    // Until the period is up, records go to the sinks as the estimator
    // produces them: a DDS subscriber waits a wake-up, not up to a period.
    for (auto left = next - std::chrono::steady_clock::now(); left.count() > 0;
         left = next - std::chrono::steady_clock::now()) {
      if (m.outputs_ready.wait(std::chrono::duration_cast<std::chrono::nanoseconds>(left).count()) >= 0)
        publisher.drain(st, lifecycle.state());
    }
    const std::int64_t now_ns = monotonic_ns();
    st.uptime_s = static_cast<double>(now_ns - m.t0_ns) * 1e-9;

    // Logs: SIGHUP reopens them (logrotate moved the file); the real-time threads' events.
    if (reopen_logs_.exchange(false)) {
      const std::string err = setup_logging(cfg_.daemon);
      spdlog::info("logs reopened{}", err.empty() ? "" : ": " + err);
    }
    for (Ring<Event>* r : {&m.imu_events, &m.motor_events, &m.estimator_events}) log_events(*r, m.t0_ns);
    m.imu_source().maintain();  // a vanished IMU device set up again, off the IMU thread

    read_realtime_status(st);
    if (st.flags.motor_line_error != 0 && !motor_line_error_logged) {
      // The motor thread keeps the errno and stops switching; this says so once.
      spdlog::error("motor lines: a step/dir/enable output failed ({}): the table no longer follows its commands",
                    std::strerror(st.flags.motor_line_error));
      motor_line_error_logged = true;
    }
    publisher.drain(st, lifecycle.state());

    // Lifecycle: a stop parks the table; static levelling starts the scheme once levelled.
    if (cfg_.daemon.run_for_s > 0.0 && st.uptime_s >= cfg_.daemon.run_for_s) request_stop("run_for_s elapsed");
    if (stop_requested_.load() && lifecycle.begin_stop(now_ns)) {
      spdlog::info("stop requested ({}): stopping the scheme, parking the table", stop_reason_.load());
      systemd.stopping();
      m.motor.request_park();
    }
    if (cfg_.estimator.level_mode == LevelMode::kStatic && m.nav_state.load() == NavState::kNavigating)
      m.motor.request_run();
    LifecycleInputs in;
    in.nav = m.nav_state.load();
    in.imu_stale = st.flags.imu_stale;
    in.rotation_stopped = st.flags.rotation_stopped;
    in.parked = st.flags.parked;
    in.park_commanded = commands.park_commanded();
    in.calibrating = calibration.active();
    st.flags.stopping = lifecycle.stopping();
    const std::optional<Transition> transition = lifecycle.update(in, now_ns, st.uptime_s);
    st.state = lifecycle.state();
    if (transition) {
      if (m.recorder)
        m.recorder->push_event(record::StateChangeRecord{
            now_ns, static_cast<std::uint16_t>(transition->from), static_cast<std::uint16_t>(transition->to),
            std::string(to_string(transition->from)) + " -> " + to_string(transition->to)});
      systemd.status(st.state);
      publisher.state_changed(st);
    }
    set_status(st, transition);

    // Timed outputs, liveness and commands; what they post takes effect now.
    publisher.tick(st);
    commands.apply(st);
    calibration.update(st, now_ns);

    systemd.watchdog({m.imu_source().loop_stats().iterations.load(), m.motor_loop.iterations.load(),
                      m.estimator_loop.iterations.load()});
  }
  teardown(st);
}

// Persist, then let the real-time threads go.
void Daemon::teardown(const DaemonStatus& st) {
  exit_code_ = st.flags.parked ? 0 : 3;
  if (!st.flags.parked) spdlog::error("table not parked within {:.1f} s", cfg_.daemon.shutdown_bound_s - 1.0);
  if (const std::string err = write_state_file(state_dir_, persisted_from(st, stop_reason_.load())); !err.empty())
    spdlog::error("state not persisted: {}", err);
  stop_threads_.store(true);
  const RunSummary sum = summary();
  spdlog::info(
      "exit: imu samples {}, records {}, rejected {}, gaps {}, clock jumps {}, stalls {}, ring overflows {}/{}/{}/{}",
      st.counters.imu_samples, st.counters.outputs, st.last.counters.rejected(), st.last.counters.gaps,
      st.last.counters.clock_jumps, st.counters.stalls, st.counters.imu_ring_overflows,
      st.counters.encoder_ring_overflows, st.counters.output_ring_overflows, st.counters.event_ring_overflows);
  spdlog::info(
      "exit: latency IMU stamp -> snapshot p50 {:.0f} us, p99 {:.0f} us, p99.9 {:.0f} us, max {:.0f} us; "
      "-> DDS/NMEA p50 {:.0f} us, p99 {:.0f} us; deadline misses imu {} motor {} estimator {}; CPU {:.2f} % of one "
      "core",
      sum.to_snapshot.p50_us, sum.to_snapshot.p99_us, sum.to_snapshot.p999_us, sum.to_snapshot.max_us,
      sum.to_sinks.p50_us, sum.to_sinks.p99_us, st.counters.imu_deadline_misses, st.counters.motor_deadline_misses,
      st.counters.estimator_deadline_misses, sum.cpu_percent);
  spdlog::info("exit: max |error| vs sim truth while navigating: pitch {:.3f} roll {:.3f} heading {:.3f} deg; code {}",
               sum.max_error_deg[0], sum.max_error_deg[1], sum.max_error_deg[2], exit_code_);
  finished_.store(true);
}

DaemonStatus Daemon::status() const {
  const std::lock_guard<std::mutex> lock(status_mutex_);
  return status_;
}

std::vector<Transition> Daemon::transitions() const {
  const std::lock_guard<std::mutex> lock(status_mutex_);
  return transitions_;
}

namespace {
LatencyFigures figures(const LatencyHistogram& h) {
  return {h.quantile_ns(0.5) * 1e-3, h.quantile_ns(0.99) * 1e-3, h.quantile_ns(0.999) * 1e-3,
          static_cast<double>(h.max_ns()) * 1e-3, h.count()};
}
}  // namespace

RunSummary Daemon::summary() const {
  RunSummary s;
  if (!impl_) return s;
  const Impl& m = *impl_;
  s.to_snapshot = figures(m.latency);
  s.to_sinks = figures(m.sink_latency);
  s.max_late_us_imu = static_cast<double>(impl_->backends.imu->loop_stats().max_late_ns.load()) * 1e-3;
  s.max_late_us_motor = static_cast<double>(m.motor_loop.max_late_ns.load()) * 1e-3;
  s.max_late_us_estimator = static_cast<double>(m.estimator_loop.max_late_ns.load()) * 1e-3;
  const double wall_s = static_cast<double>(monotonic_ns() - m.t0_ns) * 1e-9;
  s.cpu_percent = wall_s > 0.0 ? 100.0 * (cpu_seconds() - m.cpu_start_s) / wall_s : 0.0;
  for (int i = 0; i < 3; ++i) {
    s.max_error_deg[i] = m.truth_error.max_deg[i];
    s.final_error_deg[i] = m.truth_error.final_deg[i];
  }
  return s;
}

}  // namespace rotahrs::daemon
