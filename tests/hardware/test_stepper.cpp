// Stepper step timing and execution against the raised-cosine closed form
// (docs/design.md sec. 5.3), with a fake clock and line set: no real sleeping.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "motor/stepper_axis.hpp"
#include "motor/stepper_fake.hpp"
#include "motor/stepper_timing.hpp"

using namespace rotahrs;
using namespace rotahrs::motor;

namespace {

// The profile of docs/design.md sec. 5.3 written out independently: fraction of the turn done
// at u = t/T.
double fraction_closed_form(double u) { return u - std::sin(2.0 * kPi * u) / (2.0 * kPi); }

std::vector<std::int64_t> rising_step_edges(const FakeStepLines& lines) {
  std::vector<std::int64_t> t;
  for (const LineEdge& e : lines.edges()) {
    if (e.line == StepLine::kStep && e.asserted) t.push_back(e.t_ns);
  }
  return t;
}

StepperAxisSettings axis_settings() {
  StepperAxisSettings s;
  s.mechanics = {200.0, 16, 1.0};  // 3200 microsteps per table revolution
  return s;
}

}  // namespace

TEST(StepTiming, RaisedCosineInverseIsExact) {
  for (int i = 0; i <= 2000; ++i) {
    const double y = i / 2000.0;
    const double u = raised_cosine_inverse(y);
    EXPECT_NEAR(fraction_closed_form(u), y, 1e-14) << y;
  }
  // The flat ends, where the profile goes as u^3.
  for (const double y : {1e-12, 1e-9, 1e-6, 1.0 - 1e-9}) {
    EXPECT_NEAR(fraction_closed_form(raised_cosine_inverse(y)), y, 1e-15) << y;
  }
}

TEST(StepTiming, A180DegreeTurnHasOnePulsePerMicrostepAtTheMidpointCrossings) {
  const StepperMechanics m{200.0, 16, 1.0};
  const SchemeStep step{Gimbal::kOuterZ, +1, 180.0, 8.0, 0.0};
  const StepPlan plan = plan_step(step, 0.0, m);
  ASSERT_EQ(plan.pulse_offsets_ns.size(), 1600u);
  EXPECT_EQ(plan.start_position, 0);
  EXPECT_EQ(plan.end_position(), 1600);
  for (std::size_t k = 0; k < plan.pulse_offsets_ns.size(); ++k) {
    const double u = static_cast<double>(plan.pulse_offsets_ns[k]) / 8e9;
    // Pulse k+1 when the commanded angle passes k + 1/2 microsteps; 1 ns
    // rounding is at most 1600 * 2 / 8e9 of a microstep off.
    EXPECT_NEAR(fraction_closed_form(u) * 1600.0, static_cast<double>(k) + 0.5, 1e-5) << k;
    if (k > 0) {
      EXPECT_GT(plan.pulse_offsets_ns[k], plan.pulse_offsets_ns[k - 1]);
    }
  }
  // Peak 45 deg/s = 400 microsteps/s: shortest gap 2.5 ms.
  EXPECT_NEAR(static_cast<double>(plan.min_interval_ns), 2.5e6, 1e3);
  // Gearing and sense: 5:1, negative turn from 180 deg.
  const StepPlan back = plan_step({Gimbal::kInnerY, -1, 180.0, 8.0, 0.0}, kPi, {200.0, 16, 5.0});
  EXPECT_EQ(back.sense, -1);
  EXPECT_EQ(back.start_position, 8000);
  EXPECT_EQ(back.end_position(), 0);
}

TEST(StepperAxis, ExecutesA180DegreeTurnWithinOneStepPeriodOfTheProfile) {
  FakeClock clock(1'000'000'000);
  FakeStepLines lines(clock);
  StepperAxis axis(axis_settings(), lines, clock);
  const StepPlan plan = plan_step({Gimbal::kOuterZ, +1, 180.0, 8.0, 0.0}, 0.0, axis.settings().mechanics);
  const std::int64_t start = 1'000'100'000;
  axis.enable(true);
  const MoveStats st = axis.execute(plan, start);

  const std::vector<std::int64_t> t = rising_step_edges(lines);
  ASSERT_EQ(t.size(), 1600u);  // exactly the microsteps of 180 deg
  EXPECT_EQ(st.pulses, 1600u);
  EXPECT_EQ(st.late_pulses, 0u);
  EXPECT_EQ(axis.position_microsteps(), 1600);
  EXPECT_EQ(lines.position(), 1600);
  EXPECT_DOUBLE_EQ(axis.angle_rad(), kPi);
  for (std::size_t k = 0; k < t.size(); ++k) {
    // Crossing time of microstep k + 1/2 from the closed form, by bisection
    // here (independent of the planner's Newton).
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (fraction_closed_form(mid) * 1600.0 < static_cast<double>(k) + 0.5 ? lo : hi) = mid;
    }
    const double crossing_ns = static_cast<double>(start) + lo * 8e9;
    // The local step period: time for one microstep at the profile's rate.
    const double rate_per_ns = (1.0 - std::cos(2.0 * kPi * lo)) * 1600.0 / 8e9;
    const double period_ns = 1.0 / rate_per_ns;
    EXPECT_LT(std::abs(static_cast<double>(t[k]) - crossing_ns), period_ns) << k;
    EXPECT_LT(std::abs(static_cast<double>(t[k]) - crossing_ns), 2.0) << k;  // a fake clock is exact to rounding
  }
  // Direction set first, held dir_setup_ns before the first step edge; every
  // pulse exactly pulse_width_ns wide.
  ASSERT_GE(lines.edges().size(), 3u);
  EXPECT_EQ(lines.edges()[0].line, StepLine::kEnable);
  EXPECT_EQ(lines.edges()[1].line, StepLine::kDirection);
  EXPECT_TRUE(lines.edges()[1].asserted);
  EXPECT_GE(t[0] - lines.edges()[1].t_ns, axis.settings().dir_setup_ns);
  std::int64_t last_rise = 0;
  for (const LineEdge& e : lines.edges()) {
    if (e.line != StepLine::kStep) continue;
    if (e.asserted) {
      last_rise = e.t_ns;
    } else {
      EXPECT_EQ(e.t_ns - last_rise, axis.settings().pulse_width_ns);
    }
  }
}

TEST(StepperAxis, LatePulsesAreCountedAndNoStepIsLost) {
  FakeClock clock;
  FakeStepLines lines(clock);
  StepperAxis axis(axis_settings(), lines, clock);
  // Every 100th pulse wakes 1 ms late (two sleeps per pulse: deadline, width).
  clock.wake_latency_ns = [](std::uint64_t wake) { return wake % 200 == 0 ? 1'000'000 : 0; };
  const StepPlan plan = plan_step({Gimbal::kOuterZ, -1, 180.0, 8.0, 0.0}, 0.0, axis.settings().mechanics);
  const MoveStats st = axis.execute(plan, 0);
  EXPECT_EQ(st.pulses, 1600u);
  EXPECT_EQ(st.late_pulses, 16u);
  EXPECT_EQ(st.max_lateness_ns, 1'000'000);
  EXPECT_EQ(axis.late_pulses_total(), 16u);
  EXPECT_EQ(axis.position_microsteps(), -1600);
  EXPECT_EQ(lines.position(), -1600);
  EXPECT_EQ(rising_step_edges(lines).size(), 1600u);
}

TEST(StepperAxis, AWholeCycleReturnsHome) {
  FakeClock clock;
  FakeStepLines lines(clock);
  StepperAxisSettings s = axis_settings();
  s.mechanics.gear_ratio = 3.0;
  s.invert_direction = true;
  StepperAxis axis(s, lines, clock);
  const RotaryScheme scheme = RotaryScheme::paper16(8.0);
  const std::vector<StepPlan> plans = plan_cycle(scheme, Gimbal::kInnerY, s.mechanics);
  std::int64_t t0 = 0;
  std::uint64_t pulses = 0;
  for (std::size_t i = 0; i < plans.size(); ++i) {
    if (!plans[i].pulse_offsets_ns.empty()) {
      EXPECT_EQ(plans[i].start_position, axis.position_microsteps()) << "step " << i + 1;
      pulses += axis.execute(plans[i], t0).pulses;
    }
    t0 += 8'000'000'000;
  }
  EXPECT_EQ(pulses, 8u * 4800u);
  EXPECT_EQ(axis.position_microsteps(), 0);
  EXPECT_EQ(lines.position(), 0);  // inverted dir line: the driver agrees on the way back
}

TEST(StepperAxis, StopFlagEndsAMove) {
  FakeClock clock;
  FakeStepLines lines(clock);
  StepperAxis axis(axis_settings(), lines, clock);
  std::atomic<bool> stop{true};
  const MoveStats st =
      axis.execute(plan_step({Gimbal::kOuterZ, +1, 180.0, 8.0, 0.0}, 0.0, axis.settings().mechanics), 0, &stop);
  EXPECT_TRUE(st.stopped);
  EXPECT_EQ(st.pulses, 0u);
}

TEST(StepperAxis, HomingFindsTheSwitchAndSetsThePosition) {
  FakeClock clock;
  FakeStepLines lines(clock);
  StepperAxisSettings s = axis_settings();
  s.home_position_microsteps = -1600;
  StepperAxis axis(s, lines, clock);
  lines.home_active_at = [](std::int64_t pos) { return pos <= -500; };
  const HomingResult r = axis.home();
  EXPECT_TRUE(r.found);
  EXPECT_EQ(r.pulses, 500u);
  EXPECT_EQ(lines.position(), -500);
  EXPECT_EQ(axis.position_microsteps(), -1600);
  // Started on the switch: back off, then come back to its edge.
  const HomingResult again = axis.home();
  EXPECT_TRUE(again.found);
  EXPECT_EQ(again.pulses, 2u);
  EXPECT_EQ(lines.position(), -500);
}

TEST(StepperAxis, HomingGivesUpOrNeedsASwitch) {
  FakeClock clock;
  FakeStepLines lines(clock);
  StepperAxis axis(axis_settings(), lines, clock);
  EXPECT_FALSE(axis.home().found);  // no switch
  EXPECT_TRUE(lines.edges().empty());
  lines.home_active_at = [](std::int64_t) { return false; };
  const HomingResult r = axis.home();
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.pulses, 3520u);  // 1.1 revolutions
}

TEST(StepperAxis, RejectsUnusableSettings) {
  FakeClock clock;
  FakeStepLines lines(clock);
  StepperAxisSettings s = axis_settings();
  s.mechanics.microstepping = 0;
  EXPECT_THROW(StepperAxis(s, lines, clock), std::invalid_argument);
  s = axis_settings();
  s.pulse_width_ns = 0;
  EXPECT_THROW(StepperAxis(s, lines, clock), std::invalid_argument);
}
