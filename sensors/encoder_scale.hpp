#pragma once
// Encoder counts to table angle. Shared by every encoder backend (counter
// subsystem, GPIO quadrature, open-loop step counting).
#include <cmath>
#include <cstdint>

namespace rotahrs::sensors {

struct EncoderScale {
  double counts_per_rev = 4096.0;  // counts per table revolution (after x4 decoding and gearing)
  std::int64_t zero_count = 0;     // count at table angle zero (from homing or an index pulse)
  int direction = +1;              // +1 when counts grow with the right-handed table angle, else -1

  double angle_rad(std::int64_t count) const {
    // The difference first: exact in int64, and small enough for a double.
    return direction * static_cast<double>(count - zero_count) * (2.0 * 3.14159265358979323846 / counts_per_rev);
  }
  std::int64_t count_at(double angle_rad_) const {
    return zero_count + std::llround(direction * angle_rad_ * counts_per_rev / (2.0 * 3.14159265358979323846));
  }
};

// Open-loop "encoder": the stepper's own microstep position. counts_per_rev
// is microsteps per table revolution (motor::StepperMechanics).
inline EncoderScale open_loop_scale(double microsteps_per_table_rev) {
  return EncoderScale{microsteps_per_table_rev, 0, +1};
}

}  // namespace rotahrs::sensors
