#include "motor/scheme.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rotahrs::motor {

RotaryScheme RotaryScheme::paper16(double step_duration_s) {
  using G = Gimbal;
  // Steps 1-8 of the table in docs/design.md sec. 5.2; 9-16 repeat the gimbals with every sense
  // reversed, which cancels the scale-factor and misalignment terms.
  const std::pair<G, int> first_half[] = {{G::kOuterZ, +1}, {G::kInnerY, +1}, {G::kOuterZ, -1}, {G::kInnerY, -1},
                                          {G::kInnerY, +1}, {G::kOuterZ, +1}, {G::kInnerY, -1}, {G::kOuterZ, -1}};
  RotaryScheme s;
  for (int half = 0; half < 2; ++half) {
    for (const auto& [g, sense] : first_half) {
      s.steps.push_back({g, half == 0 ? sense : -sense, 180.0, step_duration_s, 0.0});
    }
  }
  return s;
}

RotaryScheme RotaryScheme::parse(const std::vector<std::string>& tokens, double angle_deg, double step_duration_s,
                                 double dwell_s) {
  RotaryScheme s;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const std::string& t = tokens[i];
    if (t.size() != 2 || (t[0] != 'z' && t[0] != 'y' && t[0] != 'Z' && t[0] != 'Y') || (t[1] != '+' && t[1] != '-')) {
      throw std::invalid_argument("scheme step " + std::to_string(i + 1) + " '" + t +
                                  "': expected a gimbal (z or y) and a sense (+ or -), e.g. \"z+\"");
    }
    s.steps.push_back({(t[0] == 'z' || t[0] == 'Z') ? Gimbal::kOuterZ : Gimbal::kInnerY, t[1] == '+' ? +1 : -1,
                       angle_deg, step_duration_s, dwell_s});
  }
  return s;
}

RotaryScheme RotaryScheme::from_tokens(const std::vector<std::string>& tokens, double angle_deg, double step_duration_s,
                                       double dwell_s) {
  RotaryScheme s = parse(tokens, angle_deg, step_duration_s, dwell_s);
  if (const std::string why = s.validate(); !why.empty()) throw std::invalid_argument(why);
  return s;
}

std::string step_token(const SchemeStep& step) {
  return std::string(step.gimbal == Gimbal::kOuterZ ? "z" : "y") + (step.sense > 0 ? "+" : "-");
}

double RotaryScheme::cycle_s() const {
  double c = 0.0;
  for (const auto& st : steps) c += st.duration_s + st.dwell_s;
  return c;
}

double RotaryScheme::accel_max_rad_s2() const {
  double a = 0.0;
  for (const auto& st : steps) a = std::max(a, 2.0 * kPi * st.angle_deg * kDegToRad / (st.duration_s * st.duration_s));
  return a;
}

TableAngles RotaryScheme::net_angles() const {
  TableAngles a;
  for (const auto& st : steps) {
    (st.gimbal == Gimbal::kOuterZ ? a.outer_z_rad : a.inner_y_rad) += st.sense * st.angle_deg * kDegToRad;
  }
  return a;
}

std::string RotaryScheme::validate() const {
  if (steps.empty()) return "the scheme has no steps";
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const auto& st = steps[i];
    const std::string where = "step " + std::to_string(i + 1) + ": ";
    if (st.sense != 1 && st.sense != -1) return where + "sense must be +1 or -1";
    if (!(st.angle_deg > 0.0) || !std::isfinite(st.angle_deg)) return where + "angle_deg must be > 0";
    if (!(st.duration_s > 0.0) || !std::isfinite(st.duration_s)) return where + "duration_s must be > 0";
    if (!(st.dwell_s >= 0.0) || !std::isfinite(st.dwell_s)) return where + "dwell_s must be >= 0";
  }
  const TableAngles net = net_angles();
  if (std::abs(net.outer_z_rad) > 1e-9 || std::abs(net.inner_y_rad) > 1e-9) {
    // A scheme that does not come home winds the cables up cycle after cycle.
    return "the scheme does not return to its start (net outer " + std::to_string(net.outer_z_rad * kRadToDeg) +
           " deg, inner " + std::to_string(net.inner_y_rad * kRadToDeg) + " deg per cycle)";
  }
  return {};
}

ProfilePoint raised_cosine(double u) {
  // angle(t) = pi t/T - 0.5 sin(2 pi t/T) for a 180 deg step (docs/design.md sec. 5.3),
  // i.e. fraction(u) = u - sin(2 pi u) / (2 pi).
  u = std::clamp(u, 0.0, 1.0);
  const double w = 2.0 * kPi * u;
  return {u - std::sin(w) / (2.0 * kPi), 1.0 - std::cos(w), 2.0 * kPi * std::sin(w),
          0.5 * u * u + (std::cos(w) - 1.0) / (4.0 * kPi * kPi)};
}

Sequencer::Sequencer(RotaryScheme scheme) : scheme_(std::move(scheme)) {
  if (const std::string why = scheme_.validate(); !why.empty()) throw std::invalid_argument("rotary scheme: " + why);
  TableAngles a;
  double t = 0.0;
  for (const auto& st : scheme_.steps) {
    step_start_s_.push_back(t);
    angles_before_.push_back(a);
    t += st.duration_s + st.dwell_s;
    (st.gimbal == Gimbal::kOuterZ ? a.outer_z_rad : a.inner_y_rad) += st.sense * st.angle_deg * kDegToRad;
  }
  cycle_s_ = t;
}

Sequencer::Place Sequencer::place(double t_s) const {
  // upper_bound - 1: the last step that started at or before the time within the cycle.
  Place p;
  p.cycles = std::floor(std::max(0.0, t_s) / cycle_s_);
  p.in_cycle_s = std::max(0.0, t_s) - p.cycles * cycle_s_;
  const auto it = std::upper_bound(step_start_s_.begin(), step_start_s_.end(), p.in_cycle_s);
  p.step = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - step_start_s_.begin()) - 1));
  return p;
}

double Sequencer::turn_end_s(double t_s) const {
  if (t_s < 0.0) t_s = 0.0;
  const Place here = place(t_s);
  const double tc = here.in_cycle_s;
  const std::size_t i = here.step;
  const double end = step_start_s_[i] + scheme_.steps[i].duration_s;
  const bool turning = tc > step_start_s_[i] && tc < end;  // at a step's start the table is still at rest
  return turning ? t_s + (end - tc) : t_s;
}

TableSegment Sequencer::segment(double t_s, std::int64_t epoch_ns) const {
  const Place here = place(t_s);
  const std::size_t i = here.step;
  const SchemeStep& st = scheme_.steps[i];
  const double start_s = here.cycles * cycle_s_ + step_start_s_[i];
  TableSegment seg;
  seg.t0_ns = plan_ns(epoch_ns, start_s);
  seg.end_ns = plan_ns(epoch_ns, start_s + st.duration_s + st.dwell_s);
  seg.duration_s = st.duration_s;
  seg.from = angles_before_[i];
  const double step_rad = st.sense * st.angle_deg * kDegToRad;
  (st.gimbal == Gimbal::kOuterZ ? seg.delta.outer_z_rad : seg.delta.inner_y_rad) = step_rad;
  return seg;
}

std::int64_t plan_ns(std::int64_t epoch_ns, double t_s) { return epoch_ns + std::llround(t_s * 1e9); }

TableAngles segment_angles(const TableSegment& s, std::int64_t t_ns) {
  // In double seconds from t0: exact to a nanosecond over any plan's span.
  const double u = s.duration_s > 0.0 ? static_cast<double>(t_ns - s.t0_ns) * 1e-9 / s.duration_s : 1.0;
  const double f = raised_cosine(u).fraction;  // clamped to [0, 1]
  return {s.from.outer_z_rad + f * s.delta.outer_z_rad, s.from.inner_y_rad + f * s.delta.inner_y_rad};
}

GimbalState Sequencer::at(double t_s) const {
  GimbalState g;
  const Place here = place(t_s);
  g.cycle = static_cast<std::size_t>(here.cycles);
  const double tc = here.in_cycle_s;
  const std::size_t i = here.step;
  const SchemeStep& st = scheme_.steps[i];
  const double u = (tc - step_start_s_[i]) / st.duration_s;
  const ProfilePoint p = raised_cosine(u);
  const double step_rad = st.sense * st.angle_deg * kDegToRad;
  const double rate = u < 1.0 ? step_rad * p.d_fraction_du / st.duration_s : 0.0;
  const double accel = u < 1.0 ? step_rad * p.d2_fraction_du2 / (st.duration_s * st.duration_s) : 0.0;

  g.angles = angles_before_[i];
  g.step_index = i;
  g.step_phase = std::min(u, 1.0);
  if (st.gimbal == Gimbal::kOuterZ) {
    g.angles.outer_z_rad += step_rad * p.fraction;
    g.outer_z_rate_rad_s = rate;
    g.outer_z_accel_rad_s2 = accel;
  } else {
    g.angles.inner_y_rad += step_rad * p.fraction;
    g.inner_y_rate_rad_s = rate;
    g.inner_y_accel_rad_s2 = accel;
  }
  return g;
}

}  // namespace rotahrs::motor
