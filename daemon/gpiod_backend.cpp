#include "daemon/gpiod_backend.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <span>
#include <system_error>

#include "motor/gpiod_lines.hpp"
#include "sensors/encoder_counter.hpp"
#include "sensors/encoder_quadrature.hpp"
#include "sensors/encoder_scale.hpp"

namespace rotahrs::daemon {
namespace {

[[noreturn]] void bad_key(const std::string& key, const std::string& what) {
  throw ConfigError("motor.backend \"gpiod\": key '" + key + "': " + what);
}

// "17" = offset 17 on the chip; anything else a line name; "" = not wired.
motor::GpioLineSettings line_setting(const std::string& text, bool active_low,
                                     motor::GpioBias bias = motor::GpioBias::kAsIs) {
  motor::GpioLineSettings l;
  l.active_low = active_low;
  l.bias = bias;
  const bool digits =
      !text.empty() && std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  if (digits)
    l.offset = std::stoi(text);
  else
    l.name = text;
  return l;
}

motor::StepperAxisSettings axis_settings(const GpiodTableSettings& g, const GpiodAxisSettings& a) {
  motor::StepperAxisSettings s;
  s.mechanics = {g.steps_per_rev, static_cast<unsigned>(g.microstepping), a.gear_ratio};
  s.invert_direction = a.invert_direction;
  s.pulse_width_ns = std::llround(g.pulse_width_us * 1e3);
  s.dir_setup_ns = std::llround(g.dir_setup_us * 1e3);
  return s;
}

std::unique_ptr<motor::StepLines> gpiod_lines(const GpiodTableSettings& g, const GpiodAxisSettings& a,
                                              const char* axis) {
  const std::string key = std::string("motor.gpiod.") + axis + ".";
  if (a.step.empty()) bad_key(key + "step", "must name the step line (an offset or a line name)");
  if (a.dir.empty()) bad_key(key + "dir", "must name the direction line (an offset or a line name)");
  motor::GpiodStepLinesSettings s;
  s.chip = g.chip;
  s.step = line_setting(a.step, g.active_low);
  s.direction = line_setting(a.dir, g.active_low);
  s.enable = line_setting(a.enable, g.active_low);
  s.home_switch = line_setting(a.home, g.home_active_low, g.home_bias);
  return std::make_unique<motor::GpiodStepLines>(s);
}

sensors::EncoderScale encoder_scale(const EncoderSettings& e, const EncoderAxisSettings& a, const char* axis) {
  if (a.direction == 0) bad_key(std::string("motor.encoder.") + axis + ".direction", "must be +1 or -1");
  return sensors::EncoderScale{e.counts_per_rev, 0, a.direction};
}

class CounterTableEncoders final : public TableEncoders {
 public:
  explicit CounterTableEncoders(const EncoderSettings& e)
      : outer_(settings(e, e.outer, "outer")),
        inner_(settings(e, e.inner, "inner")),
        outer_offset_rad_(e.outer.offset_deg * kDegToRad),
        inner_offset_rad_(e.inner.offset_deg * kDegToRad) {}

  bool read(TableAngles& out) override {
    const sensors::CounterRead o = outer_.read(), i = inner_.read();
    if (!o.ok || !i.ok) return false;
    out = {outer_.angle_rad(o.count) + outer_offset_rad_, inner_.angle_rad(i.count) + inner_offset_rad_};
    return true;
  }

 private:
  static sensors::CounterEncoderSettings settings(const EncoderSettings& e, const EncoderAxisSettings& a,
                                                  const char* axis) {
    if (a.counter.empty())
      bad_key(std::string("motor.encoder.") + axis + ".counter", "must name the counter device for kind \"counter\"");
    sensors::CounterEncoderSettings s;
    s.sysfs_root = e.sysfs_root;
    s.counter = a.counter;
    s.function = e.function;
    s.ceiling = static_cast<std::uint64_t>(e.ceiling);
    s.scale = encoder_scale(e, a, axis);
    return s;
  }
  sensors::CounterEncoder outer_, inner_;
  double outer_offset_rad_, inner_offset_rad_;
};

// Software x4 decoding of kernel-timestamped edge events, drained without
// waiting on every read.
class QuadratureTableEncoders final : public TableEncoders {
 public:
  QuadratureTableEncoders(const EncoderSettings& e, const std::string& default_chip)
      : outer_(e, e.outer, "outer", default_chip), inner_(e, e.inner, "inner", default_chip) {}

  bool read(TableAngles& out) override {
    if (!outer_.drain(events_) || !inner_.drain(events_)) return false;
    out = {outer_.angle_rad(), inner_.angle_rad()};
    return true;
  }

 private:
  struct Axis {
    motor::GpiodQuadratureEdges edges;
    sensors::QuadratureDecoder decoder;
    sensors::EncoderScale scale;
    double offset_rad;

    Axis(const EncoderSettings& e, const EncoderAxisSettings& a, const char* axis, const std::string& default_chip)
        : edges(settings(e, a, axis, default_chip)),
          decoder(edges.a_level(), edges.b_level()),
          scale(encoder_scale(e, a, axis)),
          offset_rad(a.offset_deg * kDegToRad) {}

    bool drain(std::span<sensors::EdgeEvent> buf) {
      try {
        std::size_t n = 0;
        do {
          n = edges.read(buf, 0);
          for (std::size_t k = 0; k < n; ++k) decoder.on_edge(buf[k]);
        } while (n == buf.size());
        return true;
      } catch (const std::system_error&) {
        return false;  // the line went away: no angle (the stall check takes it from there)
      }
    }
    double angle_rad() const { return scale.angle_rad(decoder.count()) + offset_rad; }

    static motor::GpiodQuadratureSettings settings(const EncoderSettings& e, const EncoderAxisSettings& a,
                                                   const char* axis, const std::string& default_chip) {
      const std::string key = std::string("motor.encoder.") + axis + ".";
      if (a.a.empty()) bad_key(key + "a", "must name the A line for kind \"quadrature\"");
      if (a.b.empty()) bad_key(key + "b", "must name the B line for kind \"quadrature\"");
      motor::GpiodQuadratureSettings s;
      s.chip = e.chip.empty() ? default_chip : e.chip;
      s.a = line_setting(a.a, false, e.bias);
      s.b = line_setting(a.b, false, e.bias);
      return s;
    }
  };
  Axis outer_, inner_;
  std::array<sensors::EdgeEvent, 256> events_{};
};

}  // namespace

StepperTable::StepperTable(const MotorSettings& s, StepperTableParts parts)
    : parts_(std::move(parts)),
      outer_(axis_settings(s.gpiod, s.gpiod.outer), *parts_.outer_lines, *parts_.clock),
      inner_(axis_settings(s.gpiod, s.gpiod.inner), *parts_.inner_lines, *parts_.clock),
      period_s_(1.0 / s.rate_hz) {
  // Pulse budget per motor period: the fastest rate followed, plus one for
  // rounding. Both axes at their budget must fit in half the period at the
  // driver's pulse timing, so a catch-up never runs into the next period.
  const double microsteps_per_deg = std::max(outer_.settings().mechanics.microsteps_per_table_rev(),
                                             inner_.settings().mechanics.microsteps_per_table_rev()) /
                                    360.0;
  max_pulses_ = static_cast<std::size_t>(std::ceil(s.gpiod.max_rate_deg_s * microsteps_per_deg / s.rate_hz)) + 1;
  const double period_ns = 1e9 / s.rate_hz;
  const double busy_ns =
      2.0 * (static_cast<double>(max_pulses_) * 2.0 * s.gpiod.pulse_width_us * 1e3 + s.gpiod.dir_setup_us * 1e3);
  if (busy_ns > 0.5 * period_ns)
    bad_key("motor.gpiod.max_rate_deg_s",
            "needs " + std::to_string(max_pulses_) + " pulses per axis per motor period (" +
                std::to_string(static_cast<long long>(busy_ns / 1e3)) +
                " us of pulsing), more than half the period: lower it or raise motor.rate_hz");
  for (motor::StepPlan* p : {&outer_plan_, &inner_plan_}) p->pulse_offsets_ns.reserve(max_pulses_);
  // Home where there is a switch (start-up, before the real-time threads):
  // the open-loop position is then the table angle.
  struct Homed {
    motor::StepperAxis& axis;
    motor::StepLines& lines;
    const char* key;
  };
  for (const Homed h : {Homed{outer_, *parts_.outer_lines, "motor.gpiod.outer.home"},
                        Homed{inner_, *parts_.inner_lines, "motor.gpiod.inner.home"}}) {
    h.axis.enable(true);
    if (h.lines.has_home_switch() && !h.axis.home().found)
      bad_key(h.key, "home switch not found within the homing search");
  }
}

StepperTable::~StepperTable() {
  outer_.enable(false);
  inner_.enable(false);
}

void StepperTable::plan_period(const motor::StepperAxis& axis, double angle_rad, double rate_rad_s,
                               motor::StepPlan& out) const {
  out.pulse_offsets_ns.clear();
  const double microstep_rad = axis.settings().mechanics.rad_per_microstep();
  const double p0 = angle_rad / microstep_rad, p1 = (angle_rad + rate_rad_s * period_s_) / microstep_rad;  // microsteps
  const std::int64_t at = axis.position_microsteps();
  const std::int64_t delta = std::llround(p1) - at;
  if (delta == 0) return;
  out.sense = delta > 0 ? +1 : -1;
  const std::size_t n = std::min(static_cast<std::size_t>(delta > 0 ? delta : -delta), max_pulses_);
  out.pulse_offsets_ns.resize(n, 0);                           // within the reserved capacity: no allocation
  const bool motion_to_follow = (p1 - p0) * out.sense > 1e-6;  // the command moves this way
  const double period_ns = period_s_ * 1e9;
  for (std::size_t k = 0; k < n; ++k) {
    double u = (static_cast<double>(k) + 0.5) / static_cast<double>(n);  // evenly, for a jump or a lag
    if (motion_to_follow) {
      // The midpoint into microstep at + sense (k + 1); crossed already (a lag): at once.
      const double midpoint = static_cast<double>(at + out.sense * static_cast<std::int64_t>(k + 1)) - 0.5 * out.sense;
      u = std::clamp((midpoint - p0) / (p1 - p0), 0.0, 1.0);
    }
    out.pulse_offsets_ns[k] = std::llround(u * period_ns);
  }
}

void StepperTable::command(const motor::GimbalState& cmd, std::int64_t) {
  plan_period(outer_, cmd.angles.outer_z_rad, cmd.outer_z_rate_rad_s, outer_plan_);
  plan_period(inner_, cmd.angles.inner_y_rad, cmd.inner_y_rate_rad_s, inner_plan_);
  // Both axes' pulses in time order, from now.
  const std::int64_t start_ns = parts_.clock->now_ns();
  const std::vector<std::int64_t>& a = outer_plan_.pulse_offsets_ns;
  const std::vector<std::int64_t>& b = inner_plan_.pulse_offsets_ns;
  for (std::size_t i = 0, j = 0; i < a.size() || j < b.size();) {
    const bool outer_next = j == b.size() || (i < a.size() && a[i] <= b[j]);
    if (outer_next)
      outer_.step_at(start_ns + a[i++], outer_plan_.sense);
    else
      inner_.step_at(start_ns + b[j++], inner_plan_.sense);
  }
}

int StepperTable::line_error() const {
  const int outer = parts_.outer_lines->line_error();
  return outer != 0 ? outer : parts_.inner_lines->line_error();
}

bool StepperTable::read_encoders(EncoderSample& out) {
  out.t_ns = parts_.clock->now_ns();
  if (parts_.encoders) return parts_.encoders->read(out.angles);
  // Open loop the step count is the angle only while the pulses reach the
  // driver: after a failed set (a removed chip: ENODEV) there is no angle.
  if (line_error() != 0) return false;
  out.angles = {sensors::open_loop_scale(outer_.settings().mechanics.microsteps_per_table_rev())
                    .angle_rad(outer_.position_microsteps()),
                sensors::open_loop_scale(inner_.settings().mechanics.microsteps_per_table_rev())
                    .angle_rad(inner_.position_microsteps())};
  return true;
}

std::unique_ptr<TableEncoders> make_table_encoders(const MotorSettings& s) {
  switch (s.encoder.kind) {
    case EncoderKind::kCounter:
      return std::make_unique<CounterTableEncoders>(s.encoder);
    case EncoderKind::kQuadrature:
      return std::make_unique<QuadratureTableEncoders>(s.encoder, s.gpiod.chip);
    case EncoderKind::kOpenLoop:
      break;
  }
  return nullptr;  // open loop: the step count
}

std::unique_ptr<TableDriver> make_gpiod_table(const MotorSettings& s) {
  StepperTableParts p;
  p.outer_lines = gpiod_lines(s.gpiod, s.gpiod.outer, "outer");
  p.inner_lines = gpiod_lines(s.gpiod, s.gpiod.inner, "inner");
  p.clock = std::make_unique<motor::MonotonicClock>();
  p.encoders = make_table_encoders(s);
  return std::make_unique<StepperTable>(s, std::move(p));
}

}  // namespace rotahrs::daemon
