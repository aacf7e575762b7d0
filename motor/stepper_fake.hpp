#pragma once
// A simulated clock and line set: tests check step logic against them, and
// the daemon can use them for a dry run without hardware.
#include <cstdint>
#include <functional>
#include <vector>

#include "motor/stepper_lines.hpp"

namespace rotahrs::motor {

// Time passes only by sleeping; wake_latency_ns (optional) adds a delay to
// each wake-up to model a loaded machine.
class FakeClock final : public StepClock {
 public:
  explicit FakeClock(std::int64_t start_ns = 0) : now_ns_(start_ns) {}
  std::int64_t now_ns() override { return now_ns_; }
  void sleep_until_ns(std::int64_t t_ns) override;
  std::function<std::int64_t(std::uint64_t wake_index)> wake_latency_ns;

 private:
  std::int64_t now_ns_;
  std::uint64_t wakes_ = 0;
};

enum class StepLine : std::uint8_t { kStep, kDirection, kEnable };

struct LineEdge {
  std::int64_t t_ns = 0;
  StepLine line = StepLine::kStep;
  bool asserted = false;
};

// Records every level change with the clock's time, and follows the motor
// position from the edges (as the driver would) to drive a home switch.
class FakeStepLines final : public StepLines {
 public:
  explicit FakeStepLines(StepClock& clock) : clock_(clock) {}
  void set_enable(bool asserted) override { record(StepLine::kEnable, asserted); }
  void set_direction(bool asserted) override;
  void set_step(bool asserted) override;
  bool has_home_switch() const override { return static_cast<bool>(home_active_at); }
  bool home_switch_active() override { return home_active_at && home_active_at(position_); }
  int line_error() const override { return line_error_errno; }

  // Home switch as a function of the motor position (microsteps, dir
  // asserted = +1); empty = no switch.
  std::function<bool(std::int64_t position)> home_active_at;
  // What line_error() reports: a removed chip's ENODEV, for instance.
  int line_error_errno = 0;

  const std::vector<LineEdge>& edges() const { return edges_; }
  std::int64_t position() const { return position_; }

 private:
  void record(StepLine line, bool asserted) { edges_.push_back({clock_.now_ns(), line, asserted}); }
  StepClock& clock_;
  std::vector<LineEdge> edges_;
  bool dir_ = false;
  bool step_ = false;
  std::int64_t position_ = 0;
};

}  // namespace rotahrs::motor
