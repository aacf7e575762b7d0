#pragma once
// Backend motor.backend = "gpiod": two motor::StepperAxis (outer z, inner y)
// on step/dir drivers, and table angles from motor.encoder.kind.
//
// Stepping runs on the motor thread inside command(), over the motor period
// that follows it: each axis enters microstep m when the commanded angle,
// moving at the commanded rate, crosses the midpoint between m-1 and m (the
// rule of motor::plan_step), so the step rate follows the raised-cosine
// profile evenly instead of coming in bursts at the motor rate. Both axes'
// pulses run in one time-ordered sequence (absolute deadlines in the
// executor). A jump or a lag, where there is no motion to follow, is caught
// up with pulses spread evenly over the period. At most
// max_pulses_per_period() per axis per period (motor.gpiod.max_rate_deg_s);
// command() returns by the end of the period and never allocates. Position
// comes from the step count; the encoders measure the real angle.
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
  int line_error() const override;

  const motor::StepperAxis& outer() const { return outer_; }
  const motor::StepperAxis& inner() const { return inner_; }
  std::size_t max_pulses_per_period() const { return max_pulses_; }

 private:
  // This period's pulses for one axis, offsets from now; no allocation.
  void plan_period(const motor::StepperAxis& axis, double angle_rad, double rate_rad_s, motor::StepPlan& out) const;

  StepperTableParts parts_;
  motor::StepperAxis outer_, inner_;
  std::size_t max_pulses_;
  double period_s_;
  motor::StepPlan outer_plan_, inner_plan_;  // offsets reserved once, refilled each period
};

// motor.encoder.kind: the counter devices or quadrature lines; nullptr for
// "open-loop". Throws naming the file, chip, line or key at fault.
std::unique_ptr<TableEncoders> make_table_encoders(const MotorSettings& s);

// The gpiod lines, monotonic clock and configured encoders. Throws
// (std::runtime_error, sensors::HardwareError, ConfigError) naming the chip,
// line, file or key at fault.
std::unique_ptr<TableDriver> make_gpiod_table(const MotorSettings& s);

}  // namespace rotahrs::daemon
