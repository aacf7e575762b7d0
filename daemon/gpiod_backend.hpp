#pragma once
// Backend motor.backend = "gpiod": two motor::StepperAxis (outer z, inner y)
// on step/dir drivers, and table angles from motor.encoder.kind.
//
// Stepping runs on the motor thread inside command(): each period the axis
// is pulsed to the commanded angle rounded to the nearest microstep, the
// pulses as close together as the driver timing allows (pulse width, dir
// setup; absolute deadlines in the executor). At most max_pulses_per_period()
// per axis per period (motor.gpiod.max_rate_deg_s), so command() blocks for
// at most that many pulse periods and never allocates; a larger jump is
// followed over the next periods. Position comes from the step count and
// the encoders measure the real angle, so this trades a smooth step rate
// (pulses in bursts at the motor rate) for no extra thread. A table that
// needs an even step rate would take a stepping thread per axis running
// motor::plan_step turns from plan_changed().
#include <array>
#include <cstdint>
#include <memory>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "motor/stepper_axis.hpp"

namespace rotahrs::daemon {

// Latches both table angles; real-time safe. false = no valid angle now.
class TableEncoders {
 public:
  virtual ~TableEncoders() = default;
  virtual bool read(TableAngles& out) = 0;
};

// The lines, clock and encoders the table runs on; owned by the table.
// encoders null = open loop (the axes' microstep positions).
struct StepperTableParts {
  std::unique_ptr<motor::StepLines> outer_lines, inner_lines;
  std::unique_ptr<motor::StepClock> clock;
  std::unique_ptr<TableEncoders> encoders;
};

class StepperTable : public TableDriver {
 public:
  // Throws ConfigError naming the motor.gpiod key at fault.
  StepperTable(const MotorSettings& s, StepperTableParts parts);
  ~StepperTable() override;

  void command(const motor::GimbalState& cmd, std::int64_t t_ns) override;
  bool read_encoders(EncoderSample& out) override;

  const motor::StepperAxis& outer() const { return outer_; }
  const motor::StepperAxis& inner() const { return inner_; }
  std::size_t max_pulses_per_period() const { return max_pulses_; }

 private:
  void follow(motor::StepperAxis& axis, motor::StepPlan& burst, double angle_rad);

  StepperTableParts parts_;
  motor::StepperAxis outer_, inner_;
  std::size_t max_pulses_;
  motor::StepPlan outer_burst_, inner_burst_;  // offsets reserved once, refilled each period
};

// motor.encoder.kind: the counter devices or quadrature lines; nullptr for
// "open-loop". Throws naming the file, chip, line or key at fault.
std::unique_ptr<TableEncoders> make_table_encoders(const MotorSettings& s);

// The gpiod lines, monotonic clock and configured encoders. Throws
// (std::runtime_error, sensors::HardwareError, ConfigError) naming the chip,
// line, file or key at fault.
std::unique_ptr<TableDriver> make_gpiod_table(const MotorSettings& s);

}  // namespace rotahrs::daemon
