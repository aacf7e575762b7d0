// The motor loop's lock onto the IMU's clock (daemon/rt.hpp PhaseLock),
// closed around a reference clock of known rate: the IMU's ticks are the
// truth here, t0 + j * period * (1 - ppm * 1e-6), rounded to ns as a
// data-ready stamp is, and the loop is PeriodicLoop's deadlines, each moved
// by the lock's shift. No threads, no sleeping: the deadlines are computed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "daemon/rt.hpp"

using rotahrs::daemon::PhaseLock;

namespace {

struct RefClock {
  std::int64_t t0_ns;
  double period_ns;  // true period, the crystal's
  std::int64_t tick(std::int64_t j) const { return t0_ns + std::llround(static_cast<double>(j) * period_ns); }
  // The newest stamp pushed by t_ns: a tick is pushed push_ns after it.
  std::int64_t newest_by(std::int64_t t_ns, std::int64_t push_ns) const {
    const auto j = static_cast<std::int64_t>(std::floor(static_cast<double>(t_ns - push_ns - t0_ns) / period_ns));
    std::int64_t k = std::max<std::int64_t>(j - 1, 0);
    while (tick(k + 1) + push_ns <= t_ns) ++k;
    return tick(k) + push_ns <= t_ns ? tick(k) : -1;
  }
};

// t_ns off the grid of the reference's nearest tick, spaced period_ns (ns).
std::int64_t grid_error_ns(const RefClock& ref, std::int64_t t_ns, std::int64_t period_ns) {
  const auto j = std::llround(static_cast<double>(t_ns - ref.t0_ns) / ref.period_ns);
  std::int64_t e_ns = t_ns - ref.tick(j);
  for (const std::int64_t k : {j - 1, j + 1})
    if (std::abs(t_ns - ref.tick(k)) < std::abs(e_ns)) e_ns = t_ns - ref.tick(k);
  e_ns %= period_ns;
  if (e_ns > period_ns / 2) e_ns -= period_ns;
  if (e_ns < -period_ns / 2) e_ns += period_ns;
  return e_ns;
}

struct LockRun {
  std::int64_t worst_late_ns = 0;   // a deadline after its target (a wake-up later than needed)
  std::int64_t worst_early_ns = 0;  // a deadline before its target (the encoder sample too early)
  std::int64_t max_step_ns = 0;     // the largest single shift
};

// Runs the loop for `ticks` deadlines from a start `phase` of a loop period
// after the reference's first tick; judges the deadlines after `settle`.
LockRun run_lock(double loop_hz, double ref_hz, double ppm, std::int64_t offset_ns, double phase, int ticks,
                 int settle) {
  const std::int64_t period_ns = std::llround(1e9 / loop_hz);
  const std::int64_t ref_nominal_ns = std::llround(1e9 / ref_hz);
  const RefClock ref{1'000'000'000, 1e9 / (ref_hz * (1.0 + ppm * 1e-6))};
  PhaseLock lock(period_ns, ref_nominal_ns, offset_ns);
  EXPECT_TRUE(lock.on());
  std::int64_t deadline_ns = ref.t0_ns + std::llround(phase * static_cast<double>(period_ns));
  LockRun r;
  constexpr std::int64_t kWakeNs = 40'000, kPushNs = 25'000;
  for (int k = 0; k < ticks; ++k) {
    // The target: the nearest reference tick plus the offset, on the loop's grid.
    if (k >= settle) {
      const std::int64_t e_ns = grid_error_ns(ref, deadline_ns - offset_ns, period_ns);
      r.worst_late_ns = std::max(r.worst_late_ns, e_ns);
      r.worst_early_ns = std::max(r.worst_early_ns, -e_ns);
    }
    const std::int64_t now_ns = deadline_ns + kWakeNs;
    const std::int64_t shift = lock.shift_ns(deadline_ns, ref.newest_by(now_ns, kPushNs), now_ns);
    r.max_step_ns = std::max(r.max_step_ns, std::abs(shift));
    deadline_ns += period_ns + shift;
  }
  return r;
}

}  // namespace

TEST(PhaseLock, AnImuOnItsOwnCrystalHasEachMotorDeadlineAtItsOffsetFromItsSamples) {
  // 10 minutes at 1 kHz and 200 Hz, the IMU 100 and 1000 ppm off either
  // way, the loop started anywhere in its period, its deadlines 5 us after
  // the IMU's ticks or 10 us before (the daemon's): after 2 s every deadline
  // is within 100 ns of its target, an IMU tick plus the offset. Before the
  // tick, a wake-up may come before the tick's push and judge the phase by
  // the tick before, one tick's drift off: 0.5 us at 200 Hz and 100 ppm.
  for (const double hz : {1000.0, 200.0})
    for (const double ppm : {100.0, -100.0, 1000.0, -1000.0})
      for (const double phase : {0.0, 0.3, 0.5, 0.93})
        for (const std::int64_t offset_ns : {5'000, -10'000}) {
          const int ticks = static_cast<int>(600.0 * hz);
          const LockRun r = run_lock(hz, hz, ppm, offset_ns, phase, ticks, static_cast<int>(2.0 * hz));
          SCOPED_TRACE(testing::Message()
                       << hz << " Hz, " << ppm << " ppm, start phase " << phase << ", offset " << offset_ns << " ns");
          const auto drift_ns = std::llround(std::abs(ppm) * 1e-6 * 1e9 / hz);
          const std::int64_t bound_ns = 100 + (offset_ns < 0 ? drift_ns : 0);
          EXPECT_LE(r.worst_late_ns, bound_ns);
          EXPECT_LE(r.worst_early_ns, bound_ns);
          EXPECT_LE(r.max_step_ns, std::llround(1e9 / hz) / 100);
        }
}

TEST(PhaseLock, WithoutTheLockTheSameClockWalksThroughThePeriod) {
  // The check above fails a lock that does nothing: with no shift the
  // deadlines of a 1 kHz loop walk against an IMU 100 ppm fast by 0.1 us a
  // tick, a whole period in 10 s.
  const RefClock ref{1'000'000'000, 1e9 / (1000.0 * (1.0 + 100e-6))};
  std::int64_t worst_ns = 0;
  for (std::int64_t k = 0; k < 20'000; ++k) {
    const std::int64_t deadline_ns = ref.t0_ns + k * 1'000'000;
    worst_ns = std::max(worst_ns, deadline_ns - ref.newest_by(deadline_ns, 0));
  }
  EXPECT_GT(worst_ns, 900'000);
}

TEST(PhaseLock, AFasterLoopLocksOneDeadlineInEveryImuPeriod) {
  // A 2 kHz motor loop beside a 1 kHz IMU: its grid holds every IMU tick.
  const LockRun r = run_lock(2000.0, 1000.0, 100.0, 5'000, 0.4, 120'000, 4'000);
  EXPECT_LE(r.worst_late_ns, 100);
  EXPECT_LE(r.worst_early_ns, 100);
}

TEST(PhaseLock, IsOffWhenThePeriodsDoNotDivideAndWithoutARecentStamp) {
  const std::int64_t ms = 1'000'000;
  EXPECT_FALSE(PhaseLock(2'500'000, ms, 0).on());  // motor slower than the IMU
  EXPECT_FALSE(PhaseLock(400'000, ms, 0).on());    // 2.5 loop periods an IMU period
  EXPECT_TRUE(PhaseLock(333'333, ms, 0).on());     // 3 kHz beside 1 kHz, rounded to ns
  PhaseLock lock(ms, ms, 5'000);
  const std::int64_t deadline = 10'000 * ms, now = deadline + 40'000;
  EXPECT_EQ(lock.shift_ns(deadline, -1, now), 0);                // no sample yet
  EXPECT_EQ(lock.shift_ns(deadline, now - 1'000 * ms, now), 0);  // the IMU stopped a second ago
  EXPECT_EQ(lock.shift_ns(deadline, now + 5 * ms, now), 0);      // a stamp off the clock (a jump)
  // A recent one moves the deadlines toward it, by a hundredth of the period at most.
  EXPECT_EQ(lock.shift_ns(deadline, deadline - 205'000, now), -ms / 100);  // 200 us late
  PhaseLock fresh(ms, ms, 5'000);
  EXPECT_EQ(fresh.shift_ns(deadline, deadline + 195'000, now), ms / 100);  // 200 us early
  PhaseLock near(ms, ms, 5'000);
  EXPECT_EQ(near.shift_ns(deadline, deadline - 5'010, now), -6);  // 10 ns late: 0.5 + 0.1 of it
}
