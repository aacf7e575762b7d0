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

// Quadrature encoder edges (libgpiod line events) for software decoding.
enum class QuadLine : std::uint8_t { kA, kB };
struct EdgeEvent {
  std::int64_t t_ns = 0;  // kernel timestamp of the edge, CLOCK_MONOTONIC ns
  QuadLine line = QuadLine::kA;
  bool rising = false;
};

}  // namespace rotahrs
