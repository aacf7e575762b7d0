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

// Quadrature encoder edges (libgpiod line events) for software decoding.
enum class QuadLine : std::uint8_t { kA, kB };
struct EdgeEvent {
  std::int64_t t_ns = 0;  // kernel timestamp of the edge, CLOCK_MONOTONIC ns
  QuadLine line = QuadLine::kA;
  bool rising = false;
};

}  // namespace rotahrs
