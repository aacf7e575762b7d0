// libgpiod adapter against a real kernel GPIO chip: a gpio-sim bank (needs
// the gpio-sim module and a bank configured through configfs). Skipped with
// a message where none exists, as on the build machines.
#include <gtest/gtest.h>

#include <optional>

#include "motor/gpiod_lines.hpp"
#include "motor/stepper_axis.hpp"
#include "tests/hardware/gpio_sim.hpp"

using namespace rotahrs::motor;

using rotahrs::testing::find_gpio_sim_chip;

TEST(GpioSim, StepLinesDriveAndReleaseARealChip) {
  const std::optional<std::string> chip = find_gpio_sim_chip();
  if (!chip) GTEST_SKIP() << rotahrs::testing::kNoGpioSimMessage;
  GpiodStepLinesSettings s;
  s.chip = *chip;
  s.step.offset = 0;
  s.direction.offset = 1;
  s.enable = {2, "", true};
  s.home_switch.offset = 3;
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
