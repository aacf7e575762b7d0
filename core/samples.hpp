#pragma once
// Fixed-size sample records that flow from the sensors to the estimator
// (through rings in the daemon, from files in replay, from the simulator).
#include <cstdint>
#include <limits>

#include "core/frames.hpp"

namespace rotahrs {

struct ImuSample {
  std::int64_t t_ns = 0;  // end of the sample interval, CLOCK_MONOTONIC ns
  Vec3 gyro_rad_s;        // mean angular rate w_ib_b over the interval
  Vec3 accel_m_s2;        // mean specific force f_b over the interval
  // Sensor die temperature, degC; NaN when the source does not measure it.
  double temperature_degC = std::numeric_limits<double>::quiet_NaN();
};

struct EncoderSample {
  std::int64_t t_ns = 0;  // time the angles were latched, CLOCK_MONOTONIC ns
  TableAngles angles;     // measured gimbal angles, rad
};

// What the table was commanded to do over a span of time: one turn of the
// rotary scheme, a move or a hold, from the motor's plan. It starts at
// `from` at t0_ns, turns through `delta` along the raised-cosine profile
// over duration_s (motor/scheme.hpp) and rests at from + delta from then
// until end_ns. The estimator takes the encoders' angles between samples
// along it (docs/design.md sec. 10.1). A default one (end_ns <= t0_ns) says
// nothing.
struct TableSegment {
  std::int64_t t0_ns = 0;   // start of the turn, CLOCK_MONOTONIC ns
  std::int64_t end_ns = 0;  // the plan says nothing from here on (next turn, a switch); INT64_MAX: none known, ns
  double duration_s = 0.0;  // of the turn; 0: a hold, s
  TableAngles from;         // at t0_ns, rad
  TableAngles delta;        // the turn, rad
  bool valid() const { return end_ns > t0_ns; }
  bool operator==(const TableSegment&) const = default;
};

template <FieldsOf<ImuSample> T, typename F>
void for_each_field(T& s, F&& f) {
  auto& [t_ns, gyro_rad_s, accel_m_s2, temperature_degC] = s;
  f("t_ns", t_ns), f("gyro_rad_s", gyro_rad_s), f("accel_m_s2", accel_m_s2), f("temperature_degC", temperature_degC);
}
template <FieldsOf<EncoderSample> T, typename F>
void for_each_field(T& s, F&& f) {
  auto& [t_ns, angles] = s;
  f("t_ns", t_ns), f("angles", angles);
}

template <FieldsOf<TableSegment> T, typename F>
void for_each_field(T& s, F&& f) {
  auto& [t0_ns, end_ns, duration_s, from, delta] = s;
  f("t0_ns", t0_ns), f("end_ns", end_ns), f("duration_s", duration_s), f("from", from), f("delta", delta);
}

// Quadrature encoder edges (libgpiod line events) for software decoding.
enum class QuadLine : std::uint8_t { kA, kB };
struct EdgeEvent {
  std::int64_t t_ns = 0;  // kernel timestamp of the edge, CLOCK_MONOTONIC ns
  QuadLine line = QuadLine::kA;
  bool rising = false;
};

}  // namespace rotahrs
