#pragma once
// Deterministic snapshots for the DDS tests: sample i is fully determined by
// i, so a subscriber in another process knows what it should have received.
#include <cmath>
#include <cstdint>

#include "ipc/snapshot.hpp"

namespace rotahrs::ipc::test {

inline Snapshot make_dds_snapshot(std::uint64_t i) {
  Snapshot s{};
  const double k = static_cast<double>(i);
  s.t_ns = static_cast<std::int64_t>(1'000'000 * i);
  s.output_count = i;
  s.heading_rad = std::fmod(0.1 * k, 2.0 * M_PI);
  // Level vehicle at that compass heading: yaw about up = -heading.
  s.q_d_n[0] = std::cos(-s.heading_rad / 2);
  s.q_d_n[3] = std::sin(-s.heading_rad / 2);
  s.pitch_rad = 1e-3 * k;
  s.roll_rad = -2e-3 * k;
  s.w_nd_d_rad_s[0] = 0.01 * k;
  s.w_nd_d_rad_s[1] = 0.02 * k;
  s.w_nd_d_rad_s[2] = -0.03 * k;
  s.accel_d_m_s2[0] = 0.1;
  s.accel_d_m_s2[1] = 0.2;
  s.accel_d_m_s2[2] = 9.8 + 1e-3 * k;
  s.sigma_pitch_rad = 0.01;
  s.sigma_roll_rad = 0.02;
  s.sigma_heading_rad = 0.05;
  s.table_az_rad = 0.5 * k;
  s.table_ay_rad = -0.25 * k;
  s.state = ROTAHRS_STATE_RUNNING;
  s.mode = ROTAHRS_MODE_ROTATING;
  s.status_flags = ROTAHRS_FLAG_ALIGNED | (i << 8);
  s.imu_samples = 10 * i;
  return s;
}

}  // namespace rotahrs::ipc::test
