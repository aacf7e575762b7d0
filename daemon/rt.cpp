#include "daemon/rt.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <system_error>

namespace rotahrs::daemon {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

timespec to_timespec(std::int64_t ns) { return {static_cast<time_t>(ns / kNsPerS), static_cast<long>(ns % kNsPerS)}; }

// Once per process for each kind: a fleet of threads repeating the same
// missing privilege says nothing new.
std::atomic<bool> warned_sched{false}, warned_affinity{false};

std::string warn_once(std::atomic<bool>& flag, const std::string& text) {
  return flag.exchange(true) ? std::string() : text;
}

// Touches the stack now so that the loop never page-faults on it later.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) {
  constexpr std::size_t kChunk = 16 * 1024;
  volatile unsigned char chunk[kChunk];
  std::memset(const_cast<unsigned char*>(chunk), 0, kChunk);
  if (bytes > kChunk) prefault_stack(bytes - kChunk);
}

}  // namespace

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

std::string setup_thread(const char* name, const ThreadRtSettings& s, std::size_t prefault_stack_bytes) {
  std::string warnings;
  pthread_setname_np(pthread_self(), name);  // 15 characters at most; failure is harmless
  if (s.priority > 0) {
    sched_param p{};
    p.sched_priority = s.priority;
    if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p); rc != 0)
      warnings += warn_once(warned_sched, std::string("SCHED_FIFO not permitted (") + std::strerror(rc) +
                                              "): real-time threads run with ordinary scheduling; ");
  }
  if (s.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(s.cpu), &set);
    if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set); rc != 0)
      warnings += warn_once(warned_affinity, std::string("CPU affinity ") + std::to_string(s.cpu) + " not applied (" +
                                                 std::strerror(rc) + "); ");
  }
  prefault_stack(prefault_stack_bytes);
  return warnings;
}

std::string lock_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return {};
  return std::string("mlockall failed (") + std::strerror(errno) +
         "): memory may page; raise LimitMEMLOCK or grant CAP_IPC_LOCK";
}

PeriodicLoop::PeriodicLoop(std::int64_t start_ns, std::int64_t period_ns, LoopStats& stats, bool catch_up)
    : next_ns_(start_ns), period_ns_(period_ns), stats_(stats), catch_up_(catch_up) {}

std::int64_t PeriodicLoop::wait() {
  next_ns_ += period_ns_;
  const timespec ts = to_timespec(next_ns_);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  const std::int64_t late_ns = monotonic_ns() - next_ns_;
  if (late_ns > stats_.max_late_ns.load(std::memory_order_relaxed))
    stats_.max_late_ns.store(late_ns, std::memory_order_relaxed);
  if (late_ns > period_ns_) {
    stats_.deadline_misses.fetch_add(1, std::memory_order_relaxed);
    if (!catch_up_) next_ns_ += (late_ns / period_ns_) * period_ns_;  // skip the deadlines already gone
  }
  stats_.iterations.fetch_add(1, std::memory_order_relaxed);
  return next_ns_;
}

namespace {
// ref_ns a whole multiple of period_ns, within the two periods' rounding to ns.
bool whole_multiple(std::int64_t ref_ns, std::int64_t period_ns) {
  if (period_ns <= 0 || ref_ns < period_ns) return false;
  const std::int64_t n = std::llround(static_cast<double>(ref_ns) / static_cast<double>(period_ns));
  return std::abs(ref_ns - n * period_ns) <= n;
}
}  // namespace

PhaseLock::PhaseLock(std::int64_t period_ns, std::int64_t ref_period_ns, std::int64_t offset_ns)
    : period_ns_(period_ns),
      ref_period_ns_(ref_period_ns),
      offset_ns_(offset_ns),
      max_step_ns_(std::max<std::int64_t>(1, period_ns / 100)),
      on_(whole_multiple(ref_period_ns, period_ns)) {}

std::int64_t PhaseLock::shift_ns(std::int64_t deadline_ns, std::int64_t ref_t_ns, std::int64_t now_ns) {
  if (!on_ || ref_t_ns < 0) return 0;
  const std::int64_t age_ns = now_ns - ref_t_ns;
  if (age_ns < -ref_period_ns_ || age_ns > 3 * ref_period_ns_) return 0;
  // Phase error in (-period/2, period/2]: positive when the deadline is late.
  std::int64_t e_ns = (deadline_ns - ref_t_ns - offset_ns_) % period_ns_;
  if (e_ns < 0) e_ns += period_ns_;
  if (e_ns > period_ns_ / 2) e_ns -= period_ns_;
  // Gains 0.5 and 0.1: the closed loop's poles at |z| = 0.71, no overshoot
  // to speak of; the integral no more than 2000 ppm of the period.
  constexpr double kP = 0.5, kI = 0.1;
  const double e = static_cast<double>(e_ns);
  const double max_step = static_cast<double>(max_step_ns_);
  integral_ns_ = std::clamp(integral_ns_ + kI * e, -2e-3 * static_cast<double>(period_ns_),
                            2e-3 * static_cast<double>(period_ns_));
  return -std::llround(std::clamp(kP * e + integral_ns_, -max_step, max_step));
}

WakeSignal::WakeSignal() : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd for a thread's wake-up");
}

WakeSignal::~WakeSignal() { ::close(fd_); }

void WakeSignal::notify() {
  notified_ns_.store(monotonic_ns(), std::memory_order_release);
  const std::uint64_t one = 1;
  // Fails only when the counter would overflow (never: the consumer resets it) or
  // with EAGAIN at that bound; the consumer is awake then anyway.
  [[maybe_unused]] const ssize_t n = ::write(fd_, &one, sizeof one);
}

std::int64_t WakeSignal::wait(std::int64_t timeout_ns) {
  pollfd p{fd_, POLLIN, 0};
  const timespec timeout = to_timespec(std::max<std::int64_t>(0, timeout_ns));
  int rc;
  while ((rc = ::ppoll(&p, 1, &timeout, nullptr)) < 0 && errno == EINTR) {
  }
  if (rc <= 0) return -1;
  std::uint64_t count = 0;  // resets the counter: the next wait sleeps until the next notify
  [[maybe_unused]] const ssize_t n = ::read(fd_, &count, sizeof count);
  return notified_ns_.load(std::memory_order_acquire);
}

int LatencyHistogram::bucket(std::int64_t ns) {
  const double us = static_cast<double>(ns) / 1000.0;
  if (us <= 1.0) return 0;
  const int b = static_cast<int>(std::ceil(std::log2(us) * 12.0));
  return b >= kBuckets ? kBuckets - 1 : b;
}

double LatencyHistogram::upper_edge_ns(int b) { return 1000.0 * std::exp2(static_cast<double>(b) / 12.0); }

void LatencyHistogram::add(std::int64_t ns) {
  counts_[static_cast<std::size_t>(bucket(ns))].fetch_add(1, std::memory_order_relaxed);
  if (ns > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(ns, std::memory_order_relaxed);
}

std::uint64_t LatencyHistogram::count() const {
  std::uint64_t n = 0;
  for (const auto& c : counts_) n += c.load(std::memory_order_relaxed);
  return n;
}

double LatencyHistogram::quantile_ns(double q) const {
  const std::uint64_t n = count();
  if (n == 0) return 0.0;
  const auto target = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(n)));
  std::uint64_t seen = 0;
  for (int b = 0; b < kBuckets; ++b) {
    seen += counts_[static_cast<std::size_t>(b)].load(std::memory_order_relaxed);
    if (seen >= target) return std::min(upper_edge_ns(b), static_cast<double>(max_ns()));
  }
  return static_cast<double>(max_ns());
}

}  // namespace rotahrs::daemon
