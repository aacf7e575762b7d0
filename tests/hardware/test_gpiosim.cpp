// libgpiod adapter against a real kernel GPIO chip: a gpio-sim bank (needs
// the gpio-sim module and a bank configured through configfs). Skipped with
// a message where none exists, as on the build machines.
#include <gtest/gtest.h>

#include <time.h>

#include <array>
#include <cstdint>
#include <fstream>
#include <optional>
#include <string>

#include "motor/gpiod_lines.hpp"
#include "motor/stepper_axis.hpp"
#include "tests/hardware/gpio_sim.hpp"

using namespace rotahrs::motor;

using rotahrs::testing::find_gpio_sim_chip;

namespace {
// Step 0, dir 1, active-low enable 2, home switch 3.
GpiodStepLinesSettings sim_step_lines(const std::string& chip) {
  GpiodStepLinesSettings s;
  s.chip = chip;
  s.step.offset = 0;
  s.direction.offset = 1;
  s.enable = {2, "", true};
  s.home_switch.offset = 3;
  return s;
}
}  // namespace

TEST(GpioSim, StepLinesDriveAndReleaseARealChip) {
  const std::optional<std::string> chip = find_gpio_sim_chip();
  if (!chip) GTEST_SKIP() << rotahrs::testing::kNoGpioSimMessage;
  const GpiodStepLinesSettings s = sim_step_lines(*chip);
  {
    GpiodStepLines lines(s);
    MonotonicClock clock;
    StepperAxisSettings as;
    StepperAxis axis(as, lines, clock);
    axis.enable(true);
    StepPlan plan;
    plan.sense = +1;
    for (int i = 0; i < 50; ++i) plan.pulse_offsets_ns.push_back(i * 200'000);
    const MoveStats st = axis.execute(plan, clock.now_ns() + 1'000'000);
    EXPECT_EQ(st.pulses, 50u);
    EXPECT_EQ(axis.position_microsteps(), 50);
    // A second request of a held line must fail...
    EXPECT_THROW(GpiodStepLines second(s), std::runtime_error);
  }
  // ...and succeed once the first owner is gone: released on exit.
  EXPECT_NO_THROW(GpiodStepLines again(s));
}

namespace {
// gpio-sim's per-line attributes (Documentation/admin-guide/gpio/gpio-sim.rst:122-134):
// <chip device>/sim_gpio<offset>/{pull,value}; /sys/bus/gpio/devices/<chip> links there.
std::string sim_attr(const std::string& chip, unsigned offset, const char* attr) {
  return "/sys/bus/gpio/devices/" + chip + "/sim_gpio" + std::to_string(offset) + "/" + attr;
}
void set_pull(const std::string& chip, unsigned offset, const char* pull) {
  std::ofstream(sim_attr(chip, offset, "pull")) << pull;
}
std::int64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

TEST(GpioSim, PullUpBiasOnAnInputReadsHigh) {
  // gpio-sim applies PIN_CONFIG_BIAS_PULL_UP (gpio-sim.c:185-194) and an
  // input follows its pull (:102-106).
  const std::optional<std::string> chip = find_gpio_sim_chip();
  if (!chip) GTEST_SKIP() << rotahrs::testing::kNoGpioSimMessage;
  GpiodStepLinesSettings s = sim_step_lines(*chip);
  s.home_switch.bias = GpioBias::kPullUp;
  GpiodStepLines lines(s);
  EXPECT_TRUE(lines.home_switch_active());
}

TEST(GpioSim, AReleasedOutputReadsItsPull) {
  // gpio-sim's free() sets the value to the pull (gpio-sim.c:219-228); the
  // default pull is down (sysfs "pull-down", :295).
  const std::optional<std::string> chip = find_gpio_sim_chip();
  if (!chip) GTEST_SKIP() << rotahrs::testing::kNoGpioSimMessage;
  set_pull(*chip, 0, "pull-down");
  {
    gpiod::chip c(*chip, gpiod::chip::OPEN_LOOKUP);
    gpiod::line l = c.get_line(0);
    l.request({"rotahrs-test", gpiod::line_request::DIRECTION_OUTPUT, 0}, 1);
    std::string v;
    std::ifstream(sim_attr(*chip, 0, "value")) >> v;
    EXPECT_EQ(v, "1");
    l.release();
  }
  std::string v;
  std::ifstream(sim_attr(*chip, 0, "value")) >> v;
  EXPECT_EQ(v, "0");
}

TEST(GpioSim, EdgeEventsAreStampedOnTheMonotonicClock) {
  // v1 line events: ktime_get_ns() in the hard interrupt
  // (gpiolib-cdev.c:2152-2163), and the edge kind is the level read in the
  // IRQ thread (:2122-2131).
  const std::optional<std::string> chip = find_gpio_sim_chip(6);
  if (!chip) GTEST_SKIP() << rotahrs::testing::kNoGpioSimMessage;
  set_pull(*chip, 4, "pull-down");
  set_pull(*chip, 5, "pull-down");
  GpiodQuadratureSettings s;
  s.chip = *chip;
  s.a.offset = 4;
  s.b.offset = 5;
  GpiodQuadratureEdges edges(s);
  EXPECT_FALSE(edges.a_level());
  const std::int64_t before = monotonic_ns();
  set_pull(*chip, 4, "pull-up");
  std::array<rotahrs::EdgeEvent, 4> out{};
  ASSERT_EQ(edges.read(out, 1000), 1u);
  const std::int64_t after = monotonic_ns();
  EXPECT_EQ(out[0].line, rotahrs::QuadLine::kA);
  EXPECT_TRUE(out[0].rising);
  EXPECT_GE(out[0].t_ns, before);
  EXPECT_LE(out[0].t_ns, after);
}
