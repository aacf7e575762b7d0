#pragma once
// What the stepper executor drives and waits on: the driver's step, dir and
// enable lines (plus an optional home switch) and a clock with absolute
// deadlines. Interfaces so the step logic is tested with fakes and run with
// libgpiod (motor/gpiod_lines.hpp) and CLOCK_MONOTONIC.
#include <cstdint>

namespace rotahrs::motor {

// A GPIO line's pull, set with the request (here, free of libgpiod, so the
// daemon's configuration names it too). kAsIs leaves whatever the pin
// controller has (no bias flag is passed: gpiolib's gpio_set_bias does
// nothing, gpiolib.c:2649-2658); a chip without the setting ignores the
// request (ENOTSUPP is optional, gpiolib.c:2615-2625), as gpio-sim does for
// kDisable (gpio-sim.c:185-199).
enum class GpioBias : std::uint8_t { kAsIs, kDisable, kPullUp, kPullDown };

// Logical levels: true = asserted. Active-low wiring is the adapter's job.
class StepLines {
 public:
  virtual ~StepLines() = default;
  virtual void set_enable(bool asserted) = 0;
  virtual void set_direction(bool asserted) = 0;
  virtual void set_step(bool asserted) = 0;
  virtual bool has_home_switch() const = 0;
  virtual bool home_switch_active() = 0;
  // errno of the first set that failed (0: none): the lines no longer
  // follow, so the step count is no longer the position.
  virtual int line_error() const { return 0; }
};

class StepClock {
 public:
  virtual ~StepClock() = default;
  virtual std::int64_t now_ns() = 0;
  // Returns at or after t_ns (absolute, same clock as now_ns).
  virtual void sleep_until_ns(std::int64_t t_ns) = 0;
};

// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME): absolute deadlines,
// so a late wake-up does not push every later pulse back.
class MonotonicClock final : public StepClock {
 public:
  std::int64_t now_ns() override;
  void sleep_until_ns(std::int64_t t_ns) override;
};

}  // namespace rotahrs::motor
