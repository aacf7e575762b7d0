#pragma once
// Real-time plumbing: per-thread scheduling, memory locking, absolute-deadline
// periodic loops with deadline-miss counters, and a latency histogram.
// Where a privilege is missing the setup warns once and carries on, so an
// unprivileged demo runs (with ordinary scheduling).
#include <array>
#include <atomic>
#include <cstdint>
#include <string>

namespace rotahrs::daemon {

std::int64_t monotonic_ns();

struct ThreadRtSettings {
  int priority = 0;  // SCHED_FIFO priority 1..99; 0 = ordinary scheduling
  int cpu = -1;      // CPU to pin to; -1 = any
};

// Applies scheduling and affinity to the calling thread and prefaults its
// stack. Returns the warnings (empty when all took effect); each kind of
// warning is returned once per process.
std::string setup_thread(const char* name, const ThreadRtSettings& settings, std::size_t prefault_stack_bytes);
// mlockall(MCL_CURRENT | MCL_FUTURE); the warning, or empty.
std::string lock_memory();

// Progress and timing of one periodic loop; written by its thread, read by
// the housekeeping thread (relaxed atomics).
struct LoopStats {
  std::atomic<std::uint64_t> iterations{0};
  std::atomic<std::uint64_t> deadline_misses{0};  // wake-ups later than one period past the deadline
  std::atomic<std::int64_t> max_late_ns{0};       // worst wake-up lateness
};

// clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC from a fixed start: the
// period does not drift with the work done in it. A wake-up more than one
// period late counts a miss; then it skips the missed deadlines, or, with
// catch_up (a sampler whose samples must not be lost), runs them back to back.
class PeriodicLoop {
 public:
  PeriodicLoop(std::int64_t start_ns, std::int64_t period_ns, LoopStats& stats, bool catch_up = false);
  // Sleeps until the next deadline; returns that deadline (ns).
  std::int64_t wait();
  std::int64_t period_ns() const { return period_ns_; }
  // Moves the deadlines from the next one on (PhaseLock).
  void shift(std::int64_t ns) { next_ns_ += ns; }

 private:
  std::int64_t next_ns_;
  std::int64_t period_ns_;
  LoopStats& stats_;
  bool catch_up_;
};

// Keeps a loop's deadlines a fixed offset from another clock's ticks: the
// motor loop's just before the IMU's sample stamps, so the encoder sample an
// IMU sample needs is there when it is, not up to a motor period later
// (an IMU on its own crystal, 100 ppm off, walks through a 1 kHz period in
// 10 s: docs/performance.md). A proportional-integral law on the phase error,
// taken modulo the loop period, so a stamp one reference tick old gives the
// same error; the integral takes up a constant rate difference, which a
// proportional law alone would leave as a lag of twice the drift a tick.
// Each shift is at most a hundredth of the period. Off (no shift) when the
// reference period is not a whole multiple of the loop's, and at a tick
// without a recent stamp (none yet, a stalled IMU, a stamp off the clock).
class PhaseLock {
 public:
  PhaseLock(std::int64_t period_ns, std::int64_t ref_period_ns, std::int64_t offset_ns);
  bool on() const { return on_; }
  // The shift (ns) for the deadlines after deadline_ns, the one just
  // reached, given the newest reference stamp ref_t_ns (< 0: none yet) as
  // seen at now_ns. Judged at the same time as the stamp, the phase error
  // is not that of a tick ahead, which would lag a rate difference's tick.
  std::int64_t shift_ns(std::int64_t deadline_ns, std::int64_t ref_t_ns, std::int64_t now_ns);

 private:
  std::int64_t period_ns_, ref_period_ns_, offset_ns_, max_step_ns_;
  bool on_;
  double integral_ns_ = 0.0;  // the shift a tick that a rate difference needs
};

// Producers tell one consumer that they pushed data (an eventfd): the consumer
// sleeps until then instead of polling on a timer of its own, so its latency
// is the kernel's wake-up, not a fraction of a period. notify() is one
// non-blocking write; neither side allocates or takes a lock.
class WakeSignal {
 public:
  WakeSignal();  // throws std::system_error when no eventfd can be had
  ~WakeSignal();
  WakeSignal(const WakeSignal&) = delete;
  WakeSignal& operator=(const WakeSignal&) = delete;
  // Producer, after its push.
  void notify();
  // Consumer: until notified or timeout_ns passed, whichever is first.
  // Returns the time of the latest notify() (CLOCK_MONOTONIC ns), -1 on the
  // timeout. Pushes before a wake-up are seen after it; a push after may
  // make the next wake-up find nothing, never a push missed.
  std::int64_t wait(std::int64_t timeout_ns);

 private:
  int fd_ = -1;
  std::atomic<std::int64_t> notified_ns_{0};
};

// Log-spaced latency histogram, 1 us .. ~1 s; one writer, relaxed atomics.
class LatencyHistogram {
 public:
  void add(std::int64_t ns);
  // Quantile q in [0, 1] (upper bucket edge, ns); max exact.
  double quantile_ns(double q) const;
  std::int64_t max_ns() const { return max_ns_.load(std::memory_order_relaxed); }
  std::uint64_t count() const;

 private:
  static constexpr int kBuckets = 240;  // 12 per octave... 20 octaves
  static int bucket(std::int64_t ns);
  static double upper_edge_ns(int b);
  std::array<std::atomic<std::uint64_t>, kBuckets> counts_{};
  std::atomic<std::int64_t> max_ns_{0};
};

}  // namespace rotahrs::daemon
