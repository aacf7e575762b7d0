// motor.backend = "gpiod": the stepper table on fake step lines and a fake
// clock (the seam under GpiodStepLines), the counter encoders on a fake
// sysfs tree, start-up errors, and a gpio-sim run where a chip exists.
// Truth: the commanded angles and the mechanics (200 steps x 16 microsteps
// = 3200 microsteps per table revolution), hand-written counts.
#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"
#include "daemon/gpiod_backend.hpp"
#include "motor/gpiod_lines.hpp"
#include "motor/scheme.hpp"
#include "motor/stepper_fake.hpp"
#include "tests/daemon/daemon_test_config.hpp"
#include "tests/hardware/gpio_sim.hpp"
#include "tests/hardware/kernel_counter.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;
using rotahrs::testing::TempTree;

namespace {

constexpr double kMicrostepsPerRev = 200.0 * 16.0;

struct FakeRig {
  motor::FakeClock* clock;
  motor::FakeStepLines *outer, *inner;
  std::unique_ptr<StepperTable> table;
};

FakeRig fake_rig(const MotorSettings& s, std::unique_ptr<TableEncoders> encoders = nullptr) {
  StepperTableParts p;
  auto clock = std::make_unique<motor::FakeClock>(1'000'000'000);
  FakeRig r{clock.get(), nullptr, nullptr, nullptr};
  auto outer = std::make_unique<motor::FakeStepLines>(*clock);
  auto inner = std::make_unique<motor::FakeStepLines>(*clock);
  r.outer = outer.get();
  r.inner = inner.get();
  p.clock = std::move(clock);
  p.outer_lines = std::move(outer);
  p.inner_lines = std::move(inner);
  p.encoders = std::move(encoders);
  r.table = std::make_unique<StepperTable>(s, std::move(p));
  return r;
}

struct Pulses {
  std::size_t count = 0;
  bool dir_asserted_at_every_pulse = true, dir_deasserted_at_every_pulse = true;
  std::int64_t min_high_ns = INT64_MAX, max_high_ns = 0;
};

Pulses pulses(const motor::FakeStepLines& lines) {
  Pulses p;
  bool dir = false;
  std::int64_t rise = 0;
  for (const motor::LineEdge& e : lines.edges()) {
    if (e.line == motor::StepLine::kDirection) dir = e.asserted;
    if (e.line != motor::StepLine::kStep) continue;
    if (e.asserted) {
      ++p.count;
      rise = e.t_ns;
      p.dir_asserted_at_every_pulse = p.dir_asserted_at_every_pulse && dir;
      p.dir_deasserted_at_every_pulse = p.dir_deasserted_at_every_pulse && !dir;
    } else {
      p.min_high_ns = std::min(p.min_high_ns, e.t_ns - rise);
      p.max_high_ns = std::max(p.max_high_ns, e.t_ns - rise);
    }
  }
  return p;
}

// Runs ticks motor periods commanding angle(k), the fake clock advancing a period each.
template <typename Angles>
void run(FakeRig& r, const MotorSettings& s, int ticks, Angles angle) {
  const auto period_ns = static_cast<std::int64_t>(1e9 / s.rate_hz);
  const std::int64_t t0 = r.clock->now_ns();
  for (int k = 0; k < ticks; ++k) {
    r.clock->sleep_until_ns(t0 + k * period_ns);
    motor::GimbalState cmd;
    cmd.angles = angle(k);
    r.table->command(cmd, r.clock->now_ns());
  }
}

}  // namespace

TEST(GpiodBackend, HalfTurnGivesTheExactMicrostepCountAndOpenLoopReadsTheCommand) {
  MotorSettings s;  // 200 Hz, 200 x 16 microsteps, gear 1, 90 deg/s budget
  FakeRig r = fake_rig(s);
  // 180 deg outer, -90 deg inner over 2 s (90 and 45 deg/s: inside the budget), then hold.
  run(r, s, 500, [](int k) {
    const double f = std::min(1.0, k / 400.0);
    return TableAngles{kPi * f, -0.5 * kPi * f};
  });
  const Pulses po = pulses(*r.outer), pi = pulses(*r.inner);
  EXPECT_EQ(po.count, static_cast<std::size_t>(kMicrostepsPerRev / 2));  // 1600
  EXPECT_EQ(pi.count, static_cast<std::size_t>(kMicrostepsPerRev / 4));  // 800
  EXPECT_TRUE(po.dir_asserted_at_every_pulse);                           // positive sense: dir asserted (not inverted)
  EXPECT_TRUE(pi.dir_deasserted_at_every_pulse);                         // negative sense
  EXPECT_EQ(po.min_high_ns, 5'000);                                      // motor.gpiod.pulse_width_us
  EXPECT_EQ(po.max_high_ns, 5'000);
  EXPECT_EQ(r.outer->position(), 1600);  // the driver's view, from the edges
  EXPECT_EQ(r.inner->position(), -800);

  EncoderSample e;
  ASSERT_TRUE(r.table->read_encoders(e));
  EXPECT_NEAR(e.angles.outer_z_rad, kPi, 1e-12);
  EXPECT_NEAR(e.angles.inner_y_rad, -0.5 * kPi, 1e-12);
  EXPECT_EQ(e.t_ns, r.clock->now_ns());
}

TEST(GpiodBackend, AJumpIsFollowedWithinThePulseBudgetPerPeriod) {
  MotorSettings s;
  FakeRig r = fake_rig(s);
  // ceil(90 deg/s * 3200/360 microsteps/deg / 200 Hz) + 1 rounding pulse.
  ASSERT_EQ(r.table->max_pulses_per_period(), 5u);
  run(r, s, 1, [](int) { return TableAngles{kPi, 0.0}; });
  EXPECT_EQ(pulses(*r.outer).count, 5u);
  EXPECT_EQ(pulses(*r.inner).count, 0u);
  run(r, s, 400, [](int) { return TableAngles{kPi, 0.0}; });  // 1600 / 5 = 320 periods suffice
  EXPECT_EQ(pulses(*r.outer).count, 1600u);
  EncoderSample e;
  ASSERT_TRUE(r.table->read_encoders(e));
  EXPECT_NEAR(e.angles.outer_z_rad, kPi, 1e-12);
}

TEST(GpiodBackend, ASchemeTurnIsSteppedAtTheProfilesOwnTimesNotInBursts) {
  MotorSettings s;  // 200 Hz, 3200 microsteps per table revolution
  FakeRig r = fake_rig(s);
  const motor::Sequencer seq(motor::RotaryScheme::paper16(8.0));
  const auto period_ns = static_cast<std::int64_t>(1e9 / s.rate_hz);
  const std::int64_t t0 = r.clock->now_ns();
  for (int k = 0; k <= 8 * 200; ++k) {  // the first turn: outer z, +180 deg in 8 s
    r.clock->sleep_until_ns(t0 + k * period_ns);
    r.table->command(seq.at(k / s.rate_hz), r.clock->now_ns());
  }
  std::vector<double> rise_s;
  for (const motor::LineEdge& e : r.outer->edges())
    if (e.line == motor::StepLine::kStep && e.asserted) rise_s.push_back(static_cast<double>(e.t_ns - t0) * 1e-9);
  ASSERT_EQ(rise_s.size(), 1600u);
  EXPECT_EQ(pulses(*r.inner).count, 0u);

  // The profile of docs/design.md sec. 5.3, angle(t) = pi (t/T - sin(2 pi t/T) / (2 pi)), enters
  // microstep m when it crosses m - 1/2 microsteps; that time by bisection.
  const double T = 8.0;
  const auto angle = [&](double t) { return kPi * (t / T - std::sin(2 * kPi * t / T) / (2 * kPi)); };
  double worst_s = 0.0, smallest_gap_s = 1.0;
  for (std::size_t m = 1; m <= rise_s.size(); ++m) {
    const double target = (static_cast<double>(m) - 0.5) * kPi / 1600.0;
    double lo = 0.0, hi = T;
    for (int i = 0; i < 60; ++i) (angle(0.5 * (lo + hi)) < target ? lo : hi) = 0.5 * (lo + hi);
    worst_s = std::max(worst_s, std::abs(rise_s[m - 1] - lo));
    if (m > 1) smallest_gap_s = std::min(smallest_gap_s, rise_s[m - 1] - rise_s[m - 2]);
  }
  std::printf("stepping a scheme turn: worst pulse time error %.1f us against the profile; smallest gap %.1f us\n",
              worst_s * 1e6, smallest_gap_s * 1e6);
  // Pulses in bursts at the motor rate would be off by up to a period (5 ms),
  // 10 us apart; at the 45 deg/s peak the profile's own gap is 2.5 ms.
  EXPECT_LT(worst_s, 200e-6);
  EXPECT_GT(smallest_gap_s, 2.0e-3);
}

TEST(GpiodBackend, InvertedDirectionAndGearing) {
  MotorSettings s;
  s.gpiod.outer.invert_direction = true;
  s.gpiod.inner.gear_ratio = 3.0;
  s.gpiod.max_rate_deg_s = 30.0;  // keeps the geared axis inside the period budget
  FakeRig r = fake_rig(s);
  run(r, s, 1400, [](int k) {
    const double f = std::min(1.0, k / 1200.0);
    return TableAngles{0.5 * kPi * f, 0.5 * kPi * f};  // 90 deg each over 6 s (15 deg/s)
  });
  const Pulses po = pulses(*r.outer), pi = pulses(*r.inner);
  EXPECT_EQ(po.count, 800u);
  EXPECT_TRUE(po.dir_deasserted_at_every_pulse);  // inverted: positive table sense = dir low
  EXPECT_EQ(pi.count, 2400u);                     // 3 x 800
  EncoderSample e;
  ASSERT_TRUE(r.table->read_encoders(e));
  EXPECT_NEAR(e.angles.outer_z_rad, 0.5 * kPi, 1e-12);
  EXPECT_NEAR(e.angles.inner_y_rad, 0.5 * kPi, 1e-12);
}

TEST(GpiodBackend, PulseBudgetBeyondHalfThePeriodIsAStartUpErrorNamingTheKey) {
  MotorSettings s;
  s.gpiod.max_rate_deg_s = 3600.0;  // 161 pulses x 10 us x 2 axes = 3.2 ms of a 5 ms period
  try {
    fake_rig(s);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("motor.gpiod.max_rate_deg_s"), std::string::npos) << e.what();
  }
}

TEST(GpiodBackend, CounterEncodersReadTheFakeSysfsCounts) {
  TempTree t;
  // ti-eqep trees as the driver presents them after probe (function
  // "increase", disabled): tests/hardware/kernel_counter.hpp.
  rotahrs::testing::kernel::make_counter(t, rotahrs::testing::kernel::ti_eqep(), 1024, 0);  // a quarter of 4096
  rotahrs::testing::kernel::make_counter(t, rotahrs::testing::kernel::ti_eqep(), 512, 1);   // an eighth
  const DaemonConfig cfg = parse_config("[motor.encoder]\nkind = \"counter\"\ncounts_per_rev = 4096\nsysfs_root = \"" +
                                            (t.root() / "sys").string() +
                                            "\"\n[motor.encoder.outer]\ncounter = \"counter0\"\noffset_deg = 10.0\n"
                                            "[motor.encoder.inner]\ncounter = \"counter1\"\ndirection = -1\n",
                                        "test");
  FakeRig r = fake_rig(cfg.motor, make_table_encoders(cfg.motor));
  EXPECT_EQ(t.read("sys/bus/counter/devices/counter0/count0/function"), "quadrature x4");
  EXPECT_EQ(t.read("sys/bus/counter/devices/counter1/count0/enable"), "1");
  EncoderSample e;
  ASSERT_TRUE(r.table->read_encoders(e));
  EXPECT_NEAR(e.angles.outer_z_rad, (90.0 + 10.0) * kDegToRad, 1e-12);
  EXPECT_NEAR(e.angles.inner_y_rad, -45.0 * kDegToRad, 1e-12);
}

TEST(GpiodBackend, OpenLoopHasNoAngleOnceALineFailed) {
  // A removed chip fails every later set with ENODEV (gpiolib-cdev.c:211-214
  // in 6.12.122): the step count stops being the table angle.
  FakeRig r = fake_rig(parse_config("", "test").motor);
  EncoderSample e;
  EXPECT_TRUE(r.table->read_encoders(e));
  EXPECT_EQ(r.table->line_error(), 0);
  r.inner->line_error_errno = ENODEV;
  EXPECT_FALSE(r.table->read_encoders(e));
  EXPECT_EQ(r.table->line_error(), ENODEV);  // what housekeeping logs and the diagnostics raise
}

TEST(GpiodBackend, MissingLinesAndDevicesAreStartUpErrorsNamingThem) {
  DaemonConfig cfg = parse_config("[motor.gpiod.outer]\nstep = \"0\"\n", "test");
  try {
    make_gpiod_table(cfg.motor);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("motor.gpiod.outer.dir"), std::string::npos) << e.what();
  }
  cfg = parse_config("[motor.encoder]\nkind = \"quadrature\"\n[motor.encoder.outer]\na = \"4\"\n", "test");
  try {
    make_table_encoders(cfg.motor);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("motor.encoder.outer.b"), std::string::npos) << e.what();
  }
}

TEST(GpiodBackend, AChipThatDoesNotExistFailsTheDaemonStartNamingTheChip) {
  TempTree t;
  DaemonConfig cfg = parse_config(short_daemon_config((t.root() / "state").string(),
                                                      "[motor.gpiod]\nchip = \"rotahrs-no-such-chip\"\n"
                                                      "[motor.gpiod.outer]\nstep = \"0\"\ndir = \"1\"\n"
                                                      "[motor.gpiod.inner]\nstep = \"STEP_Y\"\ndir = \"DIR_Y\"\n"),
                                  "test");
  cfg.motor.backend = MotorBackend::kGpiod;
  Daemon d(cfg);
  const std::string err = d.start();
  EXPECT_NE(err.find("rotahrs-no-such-chip"), std::string::npos) << err;
  d.request_stop("test");
  d.join();
}

TEST(GpiodBackend, GpioSimChipRunsTheTable) {
  const std::optional<std::string> chip = rotahrs::testing::find_gpio_sim_chip();
  if (!chip) GTEST_SKIP() << rotahrs::testing::kNoGpioSimMessage;
  DaemonConfig cfg = parse_config(
      "[motor.gpiod]\nchip = \"" + *chip +
          "\"\n[motor.gpiod.outer]\nstep = \"0\"\ndir = \"1\"\n[motor.gpiod.inner]\nstep = \"2\"\ndir = \"3\"\n",
      "test");
  std::unique_ptr<TableDriver> table = make_gpiod_table(cfg.motor);
  motor::GimbalState cmd;
  cmd.angles = {4.0 * 2.0 * kPi / kMicrostepsPerRev, -3.0 * 2.0 * kPi / kMicrostepsPerRev};  // 4 and -3 microsteps
  table->command(cmd, 0);
  EncoderSample e;
  ASSERT_TRUE(table->read_encoders(e));
  EXPECT_NEAR(e.angles.outer_z_rad, cmd.angles.outer_z_rad, 1e-12);
  EXPECT_NEAR(e.angles.inner_y_rad, cmd.angles.inner_y_rad, 1e-12);
}
