#include "motor/stepper_fake.hpp"

#include <algorithm>

namespace rotahrs::motor {

void FakeClock::sleep_until_ns(std::int64_t t_ns) {
  now_ns_ = std::max(now_ns_, t_ns);
  if (wake_latency_ns) now_ns_ += std::max<std::int64_t>(0, wake_latency_ns(wakes_));
  ++wakes_;
}

void FakeStepLines::set_direction(bool asserted) {
  dir_ = asserted;
  record(StepLine::kDirection, asserted);
}

void FakeStepLines::set_step(bool asserted) {
  // Drivers step on the rising edge.
  if (asserted && !step_) position_ += dir_ ? 1 : -1;
  step_ = asserted;
  record(StepLine::kStep, asserted);
}

}  // namespace rotahrs::motor
