// The simulated rig's IMU as the daemon takes it (make_backends): its own
// clock (sim.imu_clock_ppm) sets the spacing of its CLOCK_MONOTONIC stamps,
// as an IIO device's crystal does. Truth: 1e9 / (rate (1 + ppm 1e-6)) ns.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "daemon/backend_factory.hpp"
#include "daemon/config.hpp"
#include "daemon/table_plan.hpp"
#include "motor/scheme.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

namespace {

// Stamps of the first samples; t0 = 0 lies in the past, so the loop catches
// up period by period without sleeping.
std::vector<std::int64_t> stamps(double ppm, int n) {
  const DaemonConfig cfg =
      parse_config("[imu]\nrate_hz = 200.0\n[sim]\nimu_clock_ppm = " + std::to_string(ppm) + "\n", "sim-test.toml");
  const motor::Sequencer seq(motor::RotaryScheme::paper16(cfg.motor.step_duration_s));
  const std::unique_ptr<SimWorld> world = make_sim_world(cfg, seq, 0);
  const Backends b = make_backends(cfg, world.get(), 0);
  std::vector<std::int64_t> t;
  for (ImuSample s; static_cast<int>(t.size()) < n;)
    if (b.imu->wait_sample(s) == ImuSource::Result::kSample) t.push_back(s.t_ns);
  return t;
}

}  // namespace

TEST(SimImu, ItsClockSetsTheSpacingOfItsStamps) {
  for (const double ppm : {0.0, 100.0, -250.0, 1000.0}) {
    const std::vector<std::int64_t> t = stamps(ppm, 4);
    const auto period_ns = std::llround(1e9 / (200.0 * (1.0 + ppm * 1e-6)));
    for (std::size_t k = 1; k < t.size(); ++k) EXPECT_EQ(t[k] - t[k - 1], period_ns) << ppm << " ppm, sample " << k;
  }
  // 100 ppm is 0.5 us a sample at 200 Hz: 5 ms, a whole period, in 50 s.
  EXPECT_EQ(std::llround(1e9 / 200.0) - std::llround(1e9 / (200.0 * 1.0001)), 500);
}

TEST(SimImu, AClockBeyondAThousandPpmIsRefusedNamingTheKey) {
  try {
    parse_config("[sim]\nimu_clock_ppm = 1500.0\n", "sim-test.toml");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sim.imu_clock_ppm"), std::string::npos) << e.what();
  }
}

// The segment the estimator is told (commanded_segment) is the motor's plan
// itself: at every time, the angle it gives is the plan's (daemon/
// table_plan.hpp's evaluate, which the motor thread commands and the
// simulated table follows), across the scheme's steps, a switch mid-cycle
// to a move home (which waits for the turn in progress to end) and the hold
// after it; and a segment ends where the next one begins.
TEST(TablePlan, TheCommandedSegmentGivesThePlansAngleAtEveryTime) {
  const motor::Sequencer seq(motor::RotaryScheme::paper16(0.5));
  constexpr std::int64_t kT0Ns = 5'000'000'000;
  const double switch_s = 3.3;  // mid-turn: the move starts where the turn ends
  const TablePlan scheme{TablePlan::Kind::kScheme, 0.2, {}, {}, 0.0};
  const double move_start_s = rest_time_s(scheme, seq, switch_s);
  ASSERT_GT(move_start_s, switch_s);
  const TableAngles at_rest = evaluate(scheme, seq, move_start_s).angles;
  const PlanPair pair =
      PlanPair{scheme, scheme, 0.0}.then(move_plan(at_rest, {}, move_start_s, kPi / 4.0), move_start_s);
  double worst_rad = 0.0;
  std::int64_t last_end_ns = 0;
  TableSegment last;
  int segments = 0;
  for (double t = scheme.t0_s; t < move_start_s + 6.0; t += 0.0007) {
    const TableSegment g = commanded_segment(pair, seq, t, kT0Ns);
    ASSERT_TRUE(g.valid()) << t;
    const std::int64_t t_ns = motor::plan_ns(kT0Ns, t);
    ASSERT_GE(t_ns, g.t0_ns) << t;
    ASSERT_LE(t_ns, g.end_ns) << t;
    if (!(g == last)) {
      if (segments > 0) {
        EXPECT_EQ(g.t0_ns, last_end_ns) << "a gap or an overlap before " << t;
      }
      last = g;
      last_end_ns = g.end_ns;
      ++segments;
    }
    const TableAngles want = pair.at(seq, t).angles, got = motor::segment_angles(g, t_ns);
    worst_rad = std::max(
        {worst_rad, std::abs(got.outer_z_rad - want.outer_z_rad), std::abs(got.inner_y_rad - want.inner_y_rad)});
  }
  EXPECT_LT(worst_rad, 1e-8);  // nanosecond rounding at 2 pi rad/s
  EXPECT_GE(segments, 7);      // the scheme's steps to the switch, and the move
}
