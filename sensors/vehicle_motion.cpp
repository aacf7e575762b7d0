#include "sensors/vehicle_motion.hpp"

#include <algorithm>
#include <cmath>

#include "motor/scheme.hpp"

namespace rotahrs::sensors {

std::string validate(const VehicleMotionSettings& s) {
  if (s.kind == VehicleMotionSettings::Kind::kSwing) {
    if (!std::isfinite(s.swing_amplitude_deg) || s.swing_amplitude_deg < 0.0) return "swing_amplitude_deg must be >= 0";
    if (!(s.swing_frequency_hz > 0.0) || !std::isfinite(s.swing_frequency_hz)) return "swing_frequency_hz must be > 0";
  }
  if (s.kind == VehicleMotionSettings::Kind::kScript) {
    if (s.waypoints.empty()) return "waypoints: a script needs at least one waypoint";
    for (std::size_t i = 0; i < s.waypoints.size(); ++i) {
      const auto& w = s.waypoints[i];
      if (!std::isfinite(w.t_s) || (i > 0 && !(w.t_s > s.waypoints[i - 1].t_s)))
        return "waypoints[" + std::to_string(i) + "].t_s must increase";
      if (std::abs(w.attitude.pitch_deg) >= 80.0)
        return "waypoints[" + std::to_string(i) + "].pitch_deg must be within +-80";
    }
  }
  if (std::abs(s.initial.pitch_deg) >= 80.0) return "pitch_deg must be within +-80 (3-1-2 Euler angles)";
  return {};
}

VehicleMotion::VehicleMotion(VehicleMotionSettings settings) : s_(std::move(settings)) {}

void VehicleMotion::euler_at(double t, Euler& e, Euler& rate) const {
  auto to_euler = [](const Attitude& a) {
    return Euler{a.pitch_deg * kDegToRad, a.roll_deg * kDegToRad, yaw_rad_from_heading(a.heading_deg)};
  };
  e = to_euler(s_.initial);
  rate = Euler{};
  switch (s_.kind) {
    case VehicleMotionSettings::Kind::kStatic:
      return;
    case VehicleMotionSettings::Kind::kSwing: {
      const double w = 2.0 * kPi * s_.swing_frequency_hz;
      const double a = s_.swing_amplitude_deg * kDegToRad;
      // Heading = centre + A sin(w t); yaw is minus heading.
      e.yaw_rad -= a * std::sin(w * t);
      rate.yaw_rad = -a * w * std::cos(w * t);
      return;
    }
    case VehicleMotionSettings::Kind::kScript: {
      const auto& wp = s_.waypoints;
      if (t <= wp.front().t_s) {
        e = to_euler(wp.front().attitude);
        return;
      }
      if (t >= wp.back().t_s) {
        e = to_euler(wp.back().attitude);
        return;
      }
      const auto it =
          std::upper_bound(wp.begin(), wp.end(), t, [](double x, const MotionWaypoint& w) { return x < w.t_s; });
      const MotionWaypoint& b = *it;
      const MotionWaypoint& a = *(it - 1);
      const double span = b.t_s - a.t_s;
      // Same raised-cosine blend as the table steps: rate and acceleration
      // vanish at every waypoint, so the truth has no impulses.
      const motor::ProfilePoint p = motor::raised_cosine((t - a.t_s) / span);
      const Euler ea = to_euler(a.attitude);
      const double d_pitch = (b.attitude.pitch_deg - a.attitude.pitch_deg) * kDegToRad;
      const double d_roll = (b.attitude.roll_deg - a.attitude.roll_deg) * kDegToRad;
      // Shortest way round in heading.
      const double d_yaw = -wrap_deg_180(b.attitude.heading_deg - a.attitude.heading_deg) * kDegToRad;
      e = {ea.pitch_rad + d_pitch * p.fraction, ea.roll_rad + d_roll * p.fraction, ea.yaw_rad + d_yaw * p.fraction};
      rate = {d_pitch * p.d_fraction_du / span, d_roll * p.d_fraction_du / span, d_yaw * p.d_fraction_du / span};
      return;
    }
  }
}

VehicleState VehicleMotion::at(double t) const {
  Euler e, r;
  euler_at(t, e, r);
  // C = Rz(yaw) Rx(pitch) Ry(roll); w_nd_d = C^T dC/dt, term by term.
  const Mat3 Rx_p = Rx(e.pitch_rad), Ry_r = Ry(e.roll_rad);
  VehicleState s;
  s.C_d_n = Rz(e.yaw_rad) * Rx_p * Ry_r;
  s.w_nd_d_rad_s =
      Ry_r.transpose() * (Rx_p.transpose() * Vec3(0, 0, r.yaw_rad) + Vec3(r.pitch_rad, 0, 0)) + Vec3(0, r.roll_rad, 0);
  return s;
}

}  // namespace rotahrs::sensors
