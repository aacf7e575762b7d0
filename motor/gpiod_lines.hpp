#pragma once
// libgpiod (v1 C++ API) adapters: the stepper driver's lines and the
// quadrature encoder's edge events. Lines are requested in the constructor
// and released by the destructor (and by unwinding if a later request
// fails), so every exit path frees them.
#include <chrono>
#include <cstdint>
#include <gpiod.hpp>
#include <span>
#include <string>
#include <vector>

#include "core/samples.hpp"
#include "motor/stepper_lines.hpp"

namespace rotahrs::motor {

struct GpioLineSettings {
  int offset = -1;          // line offset on the chip, or
  std::string name;         // line name (from the device tree); used when offset < 0
  bool active_low = false;  // asserted = electrically low
  bool wired() const { return offset >= 0 || !name.empty(); }
};

struct GpiodStepLinesSettings {
  std::string chip = "gpiochip0";  // chip name, path (/dev/gpiochipN), number or label
  GpioLineSettings step;
  GpioLineSettings direction;
  GpioLineSettings enable;       // optional: unwired = driver always enabled
  GpioLineSettings home_switch;  // optional input
  std::string consumer = "rotahrsd";
};

class GpiodStepLines final : public StepLines {
 public:
  // Throws std::runtime_error naming the chip and line on failure.
  explicit GpiodStepLines(const GpiodStepLinesSettings& settings);
  // De-asserts step and enable, then releases the lines.
  ~GpiodStepLines() override;
  GpiodStepLines(const GpiodStepLines&) = delete;
  GpiodStepLines& operator=(const GpiodStepLines&) = delete;

  // Allocation-free: set through pre-built one-line bulks, since
  // gpiod::line::set_value builds a bulk and a vector on every call.
  void set_enable(bool asserted) override;
  void set_direction(bool asserted) override;
  void set_step(bool asserted) override;
  bool has_home_switch() const override { return static_cast<bool>(home_); }
  bool home_switch_active() override;

 private:
  // Owns one requested line; releasing in the destructor.
  struct Owned {
    gpiod::line line;
    gpiod::line_bulk bulk;
    Owned() = default;
    Owned(const Owned&) = delete;
    Owned& operator=(const Owned&) = delete;
    ~Owned();
    explicit operator bool() const { return static_cast<bool>(line); }
  };
  void request(Owned& o, const GpioLineSettings& s, const char* role, bool output);

  GpiodStepLinesSettings settings_;
  gpiod::chip chip_;
  Owned step_, direction_, enable_, home_;
  const std::vector<int> high_{1};
  const std::vector<int> low_{0};
};

struct GpiodQuadratureSettings {
  std::string chip = "gpiochip0";
  GpioLineSettings a;
  GpioLineSettings b;
  std::string consumer = "rotahrsd";
};

// Edge events of the A and B lines. Event timestamps come from the kernel:
// CLOCK_MONOTONIC on Linux >= 5.7 (CLOCK_REALTIME before).
class GpiodQuadratureEdges {
 public:
  explicit GpiodQuadratureEdges(const GpiodQuadratureSettings& settings);
  ~GpiodQuadratureEdges();
  GpiodQuadratureEdges(const GpiodQuadratureEdges&) = delete;
  GpiodQuadratureEdges& operator=(const GpiodQuadratureEdges&) = delete;

  bool a_level() const;
  bool b_level() const;
  // Waits up to timeout_ms, then reads pending events into out in time
  // order; returns how many. Throws std::system_error if a read fails.
  std::size_t read(std::span<EdgeEvent> out, int timeout_ms);

 private:
  gpiod::chip chip_;
  gpiod::line a_, b_;
};

}  // namespace rotahrs::motor
