#include "estimator/navigator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "motor/scheme.hpp"

namespace rotahrs {
namespace {

constexpr double kNsToS = 1e-9;
// Intervals by division: 1e7 ns / 1e9 is the double nearest 0.01 s, where
// 1e7 * 1e-9 is one ulp off, which the strapdown would integrate.
double ns_to_s(std::int64_t ns) { return static_cast<double>(ns) / 1e9; }

// Angle differences of neighbouring encoder samples are almost always
// within +-pi already: skip the division then.
double wrap_rad_pi(double a) { return std::abs(a) <= kPi ? a : std::remainder(a, 2.0 * kPi); }

// C_r_d = Rz(az) Ry(ay) from the sines and cosines (docs/design.md sec. 4.1).
Mat3 C_r_d_from(double cz, double sz, double cy, double sy) {
  Mat3 m;
  m << cz * cy, -sz, cz * sy, sz * cy, cz, sz * sy, -sy, 0.0, cy;
  return m;
}

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

EkfSensorSpec ekf_sensor_spec(const NavigatorSettings& s) {
  EkfSensorSpec e;
  e.gyro_noise_rad_s_rthz = s.gyro_noise_rad_s_rthz;
  e.gyro_bias_rad_s = s.gyro_bias_rad_s;
  e.accel_noise_m_s2_rthz = s.accel_noise_m_s2_rthz;
  e.accel_bias_m_s2 = s.accel_bias_m_s2;
  e.latitude_deg = s.ahrs.strapdown.latitude_deg;
  e.gravity_m_s2 = normal_gravity_m_s2(e.latitude_deg * kDegToRad);
  e.encoder_resolution_rad = s.encoder_resolution_deg * kDegToRad;
  return e;
}

void to_array(const Vec3& v, std::array<double, 3>& a) {
  for (std::size_t i = 0; i < 3; ++i) a[i] = v[static_cast<Eigen::Index>(i)];
}

}  // namespace

const char* to_string(InitialAttitude a) {
  switch (a) {
    case InitialAttitude::kLevel:
      return "level";
    case InitialAttitude::kGiven:
      return "given";
  }
  return "?";
}

const char* to_string(InitialHeading h) {
  switch (h) {
    case InitialHeading::kGiven:
      return "given";
    case InitialHeading::kGyrocompass:
      return "gyrocompass";
  }
  return "?";
}

const char* navigator_settings_refusal(const NavigatorSettings& s) {
  if (s.heading_source != InitialHeading::kGyrocompass) return nullptr;
  return gyrocompass_refusal(s.ahrs.strapdown.latitude_deg, s.gyrocompass_budget_s, s.gyrocompass_target_sigma_deg);
}

const char* to_string(NavState s) {
  switch (s) {
    case NavState::kWaiting:
      return "waiting";
    case NavState::kAligning:
      return "aligning";
    case NavState::kNavigating:
      return "navigating";
  }
  return "?";
}

SampleFault check_imu_sample(const ImuSample& s, const NavigatorSettings& cfg) {
  if (!finite(s.gyro_rad_s) || !finite(s.accel_m_s2)) return SampleFault::kNonFinite;
  const double gyro_abs = s.gyro_rad_s.cwiseAbs().maxCoeff();
  const double accel_abs = s.accel_m_s2.cwiseAbs().maxCoeff();
  const bool out_of_range = gyro_abs > cfg.gyro_range_rad_s || accel_abs > cfg.accel_range_m_s2;
  if (out_of_range) return SampleFault::kOutOfRange;
  const bool saturated = gyro_abs >= cfg.saturation_fraction * cfg.gyro_range_rad_s ||
                         accel_abs >= cfg.saturation_fraction * cfg.accel_range_m_s2;
  if (saturated) return SampleFault::kSaturated;
  return SampleFault::kNone;
}

namespace {
const NavigatorSettings& checked(const NavigatorSettings& s) {
  if (const char* why = navigator_settings_refusal(s)) throw std::invalid_argument(why);
  return s;
}
}  // namespace

TableAngles Navigator::Interval::mid() const {
  return {start.outer_z_rad + 0.5 * wrap_rad_pi(end.outer_z_rad - start.outer_z_rad),
          start.inner_y_rad + 0.5 * wrap_rad_pi(end.inner_y_rad - start.inner_y_rad)};
}

Navigator::Navigator(const NavigatorSettings& settings)
    : s_(checked(settings)),
      heading_{s_.heading_source, s_.heading_deg, s_.heading_sigma_deg, s_.heading_known},
      gyro_cal_on_(s_.gyro_cal || s_.heading_source == InitialHeading::kGyrocompass),
      ahrs_(settings.ahrs),
      leveller_(settings.ahrs.C_b_r),
      gyrocompass_(settings.ahrs.C_b_r, settings.level_whole_cycles ? settings.level_window_s : 0.0,
                   settings.ahrs.strapdown.latitude_deg * kDegToRad),
      w_ie_n_rad_s_(earth_rate_n_rad_s(settings.ahrs.strapdown.latitude_deg * kDegToRad)),
      gyro_cal_(settings.gyro_cal_settings, settings.ahrs.C_b_r, w_ie_n_rad_s_),
      ekf_(settings.ekf, ekf_sensor_spec(settings)),
      q_b_r_(Quat(settings.ahrs.C_b_r).normalized()),
      nominal_dt_ns_(std::llround(1e9 / settings.imu_rate_hz)),
      encoder_delay_ns_(std::llround(settings.encoder_delay_s * 1e9)),
      max_extrapolation_ns_(std::llround(settings.max_encoder_extrapolation_s * 1e9)),
      max_profile_extrapolation_ns_(max_extrapolation_ns_) {
  // A count, or what an interpolation between encoder samples as far apart
  // as an IMU gap (gap_factor periods) may be off by: more means a hole.
  const double hole_s = settings.gap_factor / settings.imu_rate_hz;
  table_tolerance_rad_ =
      std::max(settings.encoder_resolution_deg * kDegToRad, table_accel_max_rad_s2() * hole_s * hole_s / 8.0);
  // Extrapolate only as far as the table's acceleration keeps the angle
  // exact, a h (h + dt) / 2 <= that tolerance with pairs dt <= h apart;
  // beyond, a sample waits for the encoder angle after it, as without.
  if (const double a = table_accel_max_rad_s2(); a > 0.0)
    max_extrapolation_ns_ =
        std::min<std::int64_t>(max_extrapolation_ns_, std::llround(std::sqrt(table_tolerance_rad_ / a) * 1e9));
  flags_.heading_known = heading_.known;
  gyrocompass_next_check_s_ = s_.level_window_s;
}

void Navigator::set_table_status(const TableStatus& table) {
  if (table.commanded.valid()) add_segment(table.commanded);
  set_rotation_active(table.rotation_active);
  if (table.cycles_completed == cycles_seen_) return;
  cycles_seen_ = table.cycles_completed;
  if (cycles_seen_ == 0 || !gyro_cal_on_) return;  // 0: the scheme restarted from home, no cycle ended
  gyro_cal_.apply_at_cycle_end();
  flags_.gyro_cal_valid = gyro_cal_.state().estimate_valid;
  // The filter's K is what the fit left; a new fit starts it over.
  if (ekf_on() && flags_.gyro_cal_valid) ekf_.restart_scale_misalignment(true);
  counters_.gyro_cal_updates = gyro_cal_.state().cycles;
}

void Navigator::restart_levelling() {
  leveller_.reset();
  level_table_rotated_ = true;
  level_missing_s_ = 0.0;
}

void Navigator::restart_alignment() {
  restart_levelling();
  gyrocompass_.reset();
  gyrocompass_next_check_s_ = s_.level_window_s;
  state_ = have_imu_ ? NavState::kAligning : NavState::kWaiting;
  flags_.aligned = false;
}

void Navigator::set_rotation_active(bool active) {
  if (active == flags_.rotation_active) return;
  flags_.rotation_active = active;
  rotation_stopped_t_ns_ = active ? -1 : last_imu_t_ns_;
}

void Navigator::set_heading(double heading_deg) {
  heading_.deg = heading_deg;
  heading_.known = flags_.heading_known = true;
  // A heading from outside ends a gyrocompass alignment in progress: the
  // levelling finishes as with a given heading.
  heading_.source = InitialHeading::kGiven;
  if (state_ != NavState::kNavigating) return;
  if (ekf_on()) ekf_.set_heading_sigma(heading_.sigma_deg * kDegToRad);
  Attitude a = ahrs_.vehicle_attitude(last_table_);
  a.heading_deg = heading_deg;
  ahrs_.set_vehicle_attitude(dcm_from_attitude(a), last_table_);
}

void Navigator::set_installation(const Mat3& C_b_r) {
  s_.ahrs.C_b_r = C_b_r;
  ahrs_.set_installation(C_b_r);
  q_b_r_ = Quat(C_b_r).normalized();
  gyro_cal_.set_installation(C_b_r);
  ekf_.drop_clone();            // the clone's attitude is of the old installation
  leveller_ = Leveller(C_b_r);  // a levelling in progress starts over with it
  level_table_rotated_ = true;
  gyrocompass_ =
      Gyrocompass(C_b_r, s_.level_whole_cycles ? s_.level_window_s : 0.0, s_.ahrs.strapdown.latitude_deg * kDegToRad);
  if (state_ == NavState::kAligning) restart_alignment();
}

const char* gyrocompass_start_refusal(const NavigatorSettings& s) {
  if (!s.level_whole_cycles) return "gyrocompassing needs levelling over whole rotation cycles (level_mode cycle)";
  return gyrocompass_refusal(s.ahrs.strapdown.latitude_deg, s.gyrocompass_budget_s, s.gyrocompass_target_sigma_deg);
}

const char* Navigator::start_gyrocompass() {
  if (const char* why = gyrocompass_start_refusal(s_)) return why;
  heading_.source = InitialHeading::kGyrocompass;
  // The gyro's misalignment times the table's rate cancels over whole
  // cycles only, and a budget may end mid-turn (0.6 deg of it: north 13 deg
  // off at a 1-sigma of 4): the gyrocompass needs the table as its rate
  // reference (docs/estimator.md sec. 8.5), whatever gyro_cal says.
  gyro_cal_on_ = true;
  // The heading now comes from the fit; until then nothing is known of it.
  heading_.known = flags_.heading_known = false;
  restart_alignment();
  return nullptr;
}

const EncoderSample& Navigator::encoder(std::size_t age) const {
  return enc_[(enc_head_ + kEncoderHistory - 1 - age) % kEncoderHistory];
}

void Navigator::add_encoder(const EncoderSample& s) {
  const bool is_finite = std::isfinite(s.angles.outer_z_rad) && std::isfinite(s.angles.inner_y_rad);
  const bool monotonic = enc_count_ == 0 || s.t_ns > encoder(0).t_ns;
  if (!is_finite || !monotonic) {
    ++counters_.encoder_rejected;
    return;
  }
  if (enc_count_ > 0) {
    const double dt_s = static_cast<double>(s.t_ns - encoder(0).t_ns) * kNsToS;
    if (dt_s <= s_.max_encoder_interval_s) {
      const double turned_rad = std::max(std::abs(wrap_rad_pi(s.angles.outer_z_rad - encoder(0).angles.outer_z_rad)),
                                         std::abs(wrap_rad_pi(s.angles.inner_y_rad - encoder(0).angles.inner_y_rad)));
      table_rate_max_rad_s_ = std::max(table_rate_max_rad_s_, turned_rad / dt_s);
    }
  }
  enc_[enc_head_] = s;
  enc_head_ = (enc_head_ + 1) % kEncoderHistory;
  enc_count_ = std::min(enc_count_ + 1, kEncoderHistory);
}

bool Navigator::add_imu(const ImuSample& in) {
  flags_.sample_rejected = true;
  switch (check_imu_sample(in, s_)) {
    case SampleFault::kNonFinite:
      ++counters_.rejected_nonfinite;
      return false;
    case SampleFault::kOutOfRange:
      ++counters_.rejected_out_of_range;
      return false;
    case SampleFault::kSaturated:
      ++counters_.rejected_saturated;
      return false;
    case SampleFault::kNonMonotonic:
    case SampleFault::kNone:
      break;
  }

  Pending p{in, false, false};
  p.sample.t_ns = in.t_ns - imu_clock_offset_ns_;
  if (have_imu_) {
    const std::int64_t dt_ns = p.sample.t_ns - newest_imu_t_ns_;
    const bool long_step = static_cast<double>(dt_ns) > s_.gap_factor * static_cast<double>(nominal_dt_ns_);
    if (dt_ns <= 0 || long_step) {
      // Lost samples or a jumping clock? The encoder clock decides: after a
      // real gap the IMU time still matches the encoders' (to within the
      // delay and the transport lag).
      const bool encoder_known = enc_count_ > 0;
      const double disagreement_s =
          encoder_known ? std::abs(static_cast<double>(p.sample.t_ns + encoder_delay_ns_ - encoder(0).t_ns)) * kNsToS
                        : 0.0;
      // Samples stamped behind the encoder clock arrived late (a stall
      // delivers them in a burst): lost ones make that a gap, not a jump.
      const bool ahead = encoder_known && p.sample.t_ns + encoder_delay_ns_ > encoder(0).t_ns;
      const bool jumped = encoder_known && disagreement_s > s_.clock_jump_tolerance_s && (ahead || dt_ns <= 0);
      if (jumped) {
        const std::int64_t corrected = newest_imu_t_ns_ + nominal_dt_ns_;
        imu_clock_offset_ns_ += p.sample.t_ns - corrected;
        p.sample.t_ns = corrected;
        p.after_jump = true;
        ++counters_.clock_jumps;
      } else if (dt_ns <= 0) {
        ++counters_.rejected_non_monotonic;
        return false;
      } else {
        p.after_gap = true;
        ++counters_.gaps;
      }
    }
  }
  flags_.sample_rejected = false;

  if (pending_count_ == kPending) {
    // Never lose a sample: process the oldest now, with what is known.
    NavOutput dropped;
    ++counters_.pending_overflow;
    process(pending_[pending_head_], dropped);
    pending_head_ = (pending_head_ + 1) % kPending;
    --pending_count_;
  }
  pending_[(pending_head_ + pending_count_) % kPending] = p;
  ++pending_count_;
  newest_imu_t_ns_ = p.sample.t_ns;
  if (!have_imu_) {
    have_imu_ = true;
    if (state_ == NavState::kWaiting) state_ = NavState::kAligning;
  }
  return true;
}

bool Navigator::next(NavOutput& out) {
  while (pending_count_ > 0) {
    const Pending& p = pending_[pending_head_];
    const std::int64_t t_query_ns = p.sample.t_ns + encoder_delay_ns_;
    const bool bracketed = enc_count_ > 0 && encoder(0).t_ns >= t_query_ns;
    // A pair to extrapolate from, close enough for the table's acceleration
    // not to matter: near the lookup time and near each other (a pair across
    // a hole would make the angles unknown where waiting would give them).
    // And no closer to each other than the extrapolation is long: a count
    // over the pair's spacing is the line's slope error (table_at).
    const std::int64_t beyond_ns = t_query_ns - encoder(0).t_ns;
    const std::int64_t spacing_ns = enc_count_ > 1 ? encoder(0).t_ns - encoder(1).t_ns : 0;
    const bool near = enc_count_ > 1 && beyond_ns <= max_extrapolation_ns_ && spacing_ns <= max_extrapolation_ns_ &&
                      spacing_ns >= beyond_ns;
    const bool waited_enough = static_cast<double>(newest_imu_t_ns_ - p.sample.t_ns) * kNsToS > s_.max_encoder_wait_s;
    // Microseconds past the newest encoder sample (the daemon's motor loop
    // reads the encoders just before each IMU sample): exact without a wait.
    const bool just_past = !bracketed && enc_count_ > 0 && beyond_ns <= just_past_ns(p.sample.t_ns);
    // The profile's check last: it evaluates three segments, and table_at does again.
    const bool along_profile_now = !bracketed && !near && !waited_enough && !just_past &&
                                   beyond_ns <= max_profile_extrapolation_ns_ && profile_holds_at(p.sample.t_ns);
    if (!bracketed && !near && !waited_enough && !just_past && !along_profile_now) return false;
    const bool wrote = process(p, out);
    pending_head_ = (pending_head_ + 1) % kPending;
    --pending_count_;
    if (wrote) return true;
  }
  return false;
}

Navigator::Lookup Navigator::table_at(std::int64_t t_imu_ns) const {
  Lookup r;
  if (enc_count_ == 0) {
    r.extrapolated = r.unknown = true;
    return r;
  }
  const auto max_interval_ns = static_cast<std::int64_t>(s_.max_encoder_interval_s * 1e9);
  const std::int64_t t_ns = t_imu_ns + encoder_delay_ns_;
  // Newest pair (a older, b newer) around t_ns, or the end pair to extrapolate from.
  std::size_t age = 0;
  while (age + 1 < enc_count_ && encoder(age + 1).t_ns >= t_ns) ++age;
  if (enc_count_ == 1) {
    r.angles = encoder(0).angles;
    r.extrapolated = encoder(0).t_ns != t_ns;
    r.beyond_s = std::abs(static_cast<double>(t_ns - encoder(0).t_ns)) * kNsToS;
    r.unknown = std::abs(encoder(0).t_ns - t_ns) > max_interval_ns;
    r.error_rad = 2.0 * table_rate_max_rad_s_ * r.beyond_s;
    r.inexact = r.error_rad > table_tolerance_rad_;
    return r;
  }
  const EncoderSample& b = encoder(age == enc_count_ - 1 ? age - 1 : age);
  const EncoderSample& a = encoder(age == enc_count_ - 1 ? age : age + 1);
  const std::int64_t past_ns = t_ns > b.t_ns ? just_past_ns(t_imu_ns) : 0;
  // The line's; the profile's below.
  r.extrapolated = t_ns > b.t_ns + std::max(max_extrapolation_ns_, past_ns) || t_ns < a.t_ns;
  r.beyond_s = static_cast<double>(std::max<std::int64_t>({0, t_ns - b.t_ns, a.t_ns - t_ns})) * kNsToS;
  // Interpolated over a hole, or extrapolated far: the table may have turned meanwhile.
  r.unknown = b.t_ns - a.t_ns > max_interval_ns || t_ns - b.t_ns > max_interval_ns || a.t_ns - t_ns > max_interval_ns;
  const double span_s = static_cast<double>(b.t_ns - a.t_ns) * kNsToS;
  const double u_s = static_cast<double>(t_ns - a.t_ns) * kNsToS;
  // A line through two samples is off from a curve whose rate is at most R
  // by 2 R times the distance to the nearer sample; with its acceleration
  // at most A, by A u (h - u) / 2 between them and A e (e + h) / 2 at e
  // beyond them (h the span). The smaller holds.
  // Without A only extrapolated angles are bounded: the rate alone bounds
  // an interpolation by R h, 0.18 deg between 1 kHz samples at 180 deg/s,
  // where it is off by mdeg.
  const double inside_s = std::clamp(u_s, 0.0, span_s);
  const double by_rate = 2.0 * table_rate_max_rad_s_ * (std::min(inside_s, span_s - inside_s) + r.beyond_s);
  const double accel = table_accel_max_rad_s2();
  const double by_accel =
      r.beyond_s > 0.0 ? 0.5 * accel * r.beyond_s * (r.beyond_s + span_s) : 0.5 * accel * u_s * (span_s - u_s);
  r.error_rad = accel > 0.0 ? std::min(by_rate, by_accel) : (r.beyond_s > 0.0 ? by_rate : 0.0);
  // Beyond the pair its counts tilt the line: up to a count over the span
  // in slope, so a count times beyond / span in angle (two samples a few
  // microseconds apart, a late motor tick caught up, quantised to one
  // count, made a flat line 0.21 deg off mid-turn). Between them a count
  // is in the output's 1-sigma already.
  if (r.beyond_s > 0.0) r.error_rad += s_.encoder_resolution_deg * kDegToRad * r.beyond_s / std::max(span_s, 1e-9);
  r.inexact = r.error_rad > table_tolerance_rad_;
  const double dz = wrap_rad_pi(b.angles.outer_z_rad - a.angles.outer_z_rad);
  const double dy = wrap_rad_pi(b.angles.inner_y_rad - a.angles.inner_y_rad);
  r.angles.outer_z_rad = a.angles.outer_z_rad + dz * (u_s / span_s);
  r.angles.inner_y_rad = a.angles.inner_y_rad + dy * (u_s / span_s);
  if (along_profile(a, b, t_imu_ns, inside_s / span_s, r))
    r.extrapolated = t_ns > b.t_ns + std::max(max_profile_extrapolation_ns_, past_ns) || t_ns < a.t_ns;
  return r;
}

double Navigator::table_rate_cap_rad_s(std::int64_t from_ns, std::int64_t t_imu_ns) const {
  double rate_rad_s = table_rate_max_rad_s_;
  const std::int64_t from_imu_ns = from_ns - encoder_delay_ns_;
  for (std::size_t i = 0; i < segment_count_; ++i) {
    const TableSegment& g = segments_[i];
    if (g.t0_ns > t_imu_ns || g.end_ns < from_imu_ns || g.duration_s <= 0.0) continue;
    // The raised cosine's peak is twice its mean rate.
    const double turn_rad = std::max(std::abs(g.delta.outer_z_rad), std::abs(g.delta.inner_y_rad));
    rate_rad_s = std::max(rate_rad_s, 2.0 * turn_rad / g.duration_s);
  }
  return 2.0 * rate_rad_s;
}

std::int64_t Navigator::just_past_ns(std::int64_t t_imu_ns) const {
  if (enc_count_ == 0) return 0;
  const double cap_rad_s = table_rate_cap_rad_s(encoder(0).t_ns, t_imu_ns);
  if (!(cap_rad_s > 0.0)) return 0;
  return static_cast<std::int64_t>(table_tolerance_rad_ / (2.0 * cap_rad_s) * 1e9);
}

bool Navigator::profile_holds_at(std::int64_t t_imu_ns) const {
  // The newest pair follows the profile, which covers the sample's time,
  // and within the tolerance of an exact angle: the angle needs no later
  // encoder sample. (A stall that begins after the newest sample is not
  // seen by the samples before the next one: their bound covers it.)
  if (enc_count_ < 2 || s_.table_tracking_deg < 0.0) return false;
  if (2.0 * s_.table_tracking_deg * kDegToRad > table_tolerance_rad_) return false;
  Lookup probe;
  probe.error_rad = std::numeric_limits<double>::infinity();
  return along_profile(encoder(1), encoder(0), t_imu_ns, 1.0, probe);
}

bool Navigator::along_profile(const EncoderSample& a, const EncoderSample& b, std::int64_t t_imu_ns, double w,
                              Lookup& r) const {
  // The line through two encoder samples misses the table's acceleration
  // between them (mid-turn at 200 Hz up to 0.01 deg; a gyrocompass fit
  // started there took its jitter for Earth rate, north 4.6 deg off). The
  // commanded profile has it: the angle is the profile's plus the encoders'
  // offset from it, interpolated, and held beyond the pair.
  if (s_.table_tracking_deg < 0.0) return false;
  TableAngles p, pa, pb;
  if (!commanded_at(t_imu_ns, p) || !commanded_at(a.t_ns - encoder_delay_ns_, pa) ||
      !commanded_at(b.t_ns - encoder_delay_ns_, pb))
    return false;
  const double track_rad = s_.table_tracking_deg * kDegToRad;
  const double off_z_a = wrap_rad_pi(a.angles.outer_z_rad - pa.outer_z_rad);
  const double off_z_b = wrap_rad_pi(b.angles.outer_z_rad - pb.outer_z_rad);
  const double off_y_a = wrap_rad_pi(a.angles.inner_y_rad - pa.inner_y_rad);
  const double off_y_b = wrap_rad_pi(b.angles.inner_y_rad - pb.inner_y_rad);
  // Offsets that moved by more than the tracking and a count allow: the
  // table is not following its commands (stalled, or the plan told is not
  // the one it runs).
  // (1e-7 rad: the nanosecond stamps' rounding at the table's top rate, and more.)
  const double allowed_rad = 2.0 * track_rad + s_.encoder_resolution_deg * kDegToRad + 1e-7;
  const bool following = std::abs(off_z_b - off_z_a) <= allowed_rad && std::abs(off_y_b - off_y_a) <= allowed_rad;
  if (!following) return false;
  // In the encoders' own convention (the profile's angles may be a turn apart).
  r.angles.outer_z_rad += wrap_rad_pi(p.outer_z_rad + off_z_a + w * (off_z_b - off_z_a) - r.angles.outer_z_rad);
  r.angles.inner_y_rad += wrap_rad_pi(p.inner_y_rad + off_y_a + w * (off_y_b - off_y_a) - r.angles.inner_y_rad);
  // Past the newest encoder sample the table may have stopped since (a
  // stall that no sample shows yet): off by up to the profile's motion
  // since then, or than twice what it may turn in that time. (The line's
  // bounds there assume no stall.)
  if (t_imu_ns > b.t_ns - encoder_delay_ns_) {
    const double motion_rad = std::max(std::abs(wrap_rad_pi(p.outer_z_rad - pb.outer_z_rad)),
                                       std::abs(wrap_rad_pi(p.inner_y_rad - pb.inner_y_rad)));
    const double beyond_s = static_cast<double>(t_imu_ns + encoder_delay_ns_ - b.t_ns) * kNsToS;
    const double by_rate = 2.0 * table_rate_cap_rad_s(b.t_ns, t_imu_ns) * beyond_s;
    r.error_rad = by_rate > 0.0 ? std::min(2.0 * track_rad + motion_rad, by_rate) : 2.0 * track_rad + motion_rad;
  } else {
    r.error_rad = std::min(r.error_rad, 2.0 * track_rad);
  }
  r.inexact = r.error_rad > table_tolerance_rad_;
  return true;
}

void Navigator::add_segment(const TableSegment& seg) {
  // Told again each pass; a revised one (a switch cutting a hold short)
  // replaces what started at or after it.
  while (segment_count_ > 0 && segments_[segment_count_ - 1].t0_ns >= seg.t0_ns) {
    if (segments_[segment_count_ - 1] == seg) return;
    --segment_count_;
  }
  if (segment_count_ == kSegmentHistory) {
    std::move(segments_.begin() + 1, segments_.end(), segments_.begin());
    --segment_count_;
  }
  segments_[segment_count_++] = seg;
}

bool Navigator::commanded_at(std::int64_t t_ns, TableAngles& out) const {
  for (std::size_t i = segment_count_; i-- > 0;) {
    const TableSegment& g = segments_[i];
    if (g.t0_ns > t_ns) continue;
    if (t_ns > g.end_ns) return false;  // after its end and before the next one told: a segment missed
    out = motor::segment_angles(g, t_ns);
    return true;
  }
  return false;
}

void Navigator::start_navigating(std::int64_t t_ns, double level_sigma_deg, double heading_sigma_deg,
                                 double ekf_tilt_sigma_deg) {
  level_sigma_deg_ = level_sigma_deg;
  if (ekf_on()) ekf_.start(ekf_tilt_sigma_deg * kDegToRad, heading_sigma_deg * kDegToRad);
  ekf_window_open_ = false;
  bridge_sigma_deg_ = 0.0;
  aligned_t_ns_ = t_ns;
  state_ = NavState::kNavigating;
  flags_.aligned = true;
}

Mat3 Navigator::provisional_C_b_n(const TableAngles& table) const {
  return C_d_n_from_level(leveller_.estimate(), heading_.deg) * C_r_d(table) * s_.ahrs.C_b_r;
}

bool Navigator::process(const Pending& p, NavOutput& out) {
  const ImuSample& s = p.sample;
  const double nominal_dt_s = ns_to_s(nominal_dt_ns_);
  const Lookup table = table_at(s.t_ns);
  if (table.extrapolated) ++counters_.encoder_extrapolated;
  if (table.unknown) ++counters_.table_unknown;
  flags_.encoder_extrapolated = table.extrapolated;
  flags_.table_unknown = table.unknown;
  // What the line through the encoder samples may be off by, on each
  // gimbal: the output's 1-sigma says so (the fault matrix under load found
  // records 7 sigma off mid-turn when extrapolated, and a gyrocompass
  // command under load 5 deg across a 0.1 s hole in the encoder samples).
  table_angle_sigma_deg_ = std::sqrt(2.0) * table.error_rad * kRadToDeg;
  flags_.imu_gap = p.after_gap;
  flags_.clock_jump = p.after_jump;
  if (p.after_gap || p.after_jump || table.unknown || table.extrapolated || table.inexact) {
    // What the vehicle did in the hole is not known: no rest spans it.
    // Only a held clone needs dropping: under load every extrapolated
    // sample comes here, and the filter's covariance blocks need no rewrite.
    if (ekf_.clone_valid()) ekf_.drop_clone();
    rest_dwell_s_ = 0.0;
    turned_since_clone_ = false;
  }
  // The gyro gives the mean rate over the interval since the previous
  // sample; after a gap or at the first sample that interval is a nominal one.
  const bool fresh_start = p.after_gap || counters_.imu_accepted == 0;
  ++counters_.imu_accepted;
  const Lookup before =
      fresh_start ? table_at(s.t_ns - nominal_dt_ns_)
                  : Lookup{last_table_, false, last_table_unknown_, 0.0, last_table_error_rad_, last_table_inexact_};
  const Interval iv{before.angles, table.angles, fresh_start ? nominal_dt_s : ns_to_s(s.t_ns - last_imu_t_ns_)};
  const double gap_s = ns_to_s(s.t_ns - last_imu_t_ns_);

  if (state_ == NavState::kAligning && s_.initial_attitude == InitialAttitude::kGiven) {
    // Known at the start of this sample's interval: integrate the sample from there.
    ahrs_.set_vehicle_attitude(dcm_from_attitude(s_.given_attitude), iv.start);
    // The paper's budget takes a given attitude as exact; the filter starts from its configured 1-sigma.
    const double given_sigma_deg = ekf_on() ? s_.ekf.given_sigma_deg : 0.0;
    start_navigating(s.t_ns - nominal_dt_ns_, given_sigma_deg, given_sigma_deg, given_sigma_deg);
  }

  Vec3 gyro_rad_s = s.gyro_rad_s;
  if (gyro_cal_on_) {
    // The table is the rate reference in every state: a fit from the
    // levelling cycle is ready when navigation starts (docs/design.md sec. 9).
    if (p.after_gap || p.after_jump || table.unknown || table.inexact) gyro_cal_.interrupt();
    const Mat3 C_b_n = state_ == NavState::kNavigating ? ahrs_.q_b_n().toRotationMatrix() : provisional_C_b_n(iv.start);
    gyro_cal_.add(s.gyro_rad_s, iv.length_s, table.angles, C_b_n);
    gyro_rad_s = gyro_cal_.correct(s.gyro_rad_s);
    counters_.gyro_cal_steps_used = gyro_cal_.state().steps_used;
    counters_.gyro_cal_steps_rejected = gyro_cal_.state().steps_rejected;
  }

  if (state_ == NavState::kNavigating && (p.after_gap || p.after_jump)) {
    // Carried across only when short and with the table known on both sides
    // (the encoders give the table's motion in the gap); otherwise nothing
    // is known of what the vehicle or the table did: level again, and the
    // heading is unknown until a reference gives it again. A clock jump
    // loses no time (the offset was re-estimated from the encoder clock).
    const bool short_enough = p.after_jump || gap_s <= s_.max_bridge_s;
    const bool bridgeable = short_enough && !before.unknown && !last_table_unknown_;
    if (!bridgeable) {
      // The heading of the last sample whose table angles were measured:
      // the best guess to level with, flagged unknown all the same.
      const Mat3 C_d_n_known = vehicle_dcm(last_known_q_b_n_.toRotationMatrix(), s_.ahrs.C_b_r, last_known_table_);
      heading_.deg = attitude_from_dcm(C_d_n_known).heading_deg;
      heading_.known = flags_.heading_known = false;
      restart_alignment();
      ++counters_.realignments;
    } else if (p.after_gap) {
      // The sample covers its own period; the vehicle may have turned in the rest.
      const double hidden_deg = s_.vehicle_rate_bound_deg_s * std::max(0.0, gap_s - nominal_dt_s);
      bridge_sigma_deg_ = std::hypot(bridge_sigma_deg_, hidden_deg);
      if (ekf_on()) ekf_.inflate_attitude(hidden_deg * kDegToRad);
    }
  }

  if (state_ == NavState::kAligning) {
    // The vehicle is at rest while it levels: the table moves, the vehicle
    // does not. The accelerometer bias cancels only over a whole cycle of
    // table positions: samples lost in a gap, or left out because their
    // table angles are a guess, leave part of it. A little lost time grows
    // the 1-sigma; more starts the window over (the fault matrix found a
    // freeze mid-levelling 4 sigma off), and so does a sample whose table
    // angle is off by more than a count. The gyrocompass fits the gyro bias
    // with the Earth rate, so it takes the intervals it has and goes on,
    // chaining those with inexact ends (estimator/gyrocompass.hpp).
    if (p.after_gap) level_missing_s_ += std::max(0.0, gap_s - nominal_dt_s);
    const bool table_exact = !table.unknown && !table.inexact;
    if (!table_exact) level_missing_s_ += nominal_dt_s;
    if (level_missing_s_ > s_.level_max_missing_fraction * s_.level_window_s) {
      restart_levelling();
      ++counters_.level_restarts;
    }
    // The specific force is the interval's mean: into d with the table at
    // mid-interval. At the end angle it lags half a sample of the table's
    // turn (0.9 deg at 180 deg/s and 200 Hz), which cancels over whole
    // cycles only; a window that lost samples mid-turn kept 0.4 deg of roll.
    if (table_exact) leveller_.add(s.accel_m_s2, iv.mid(), nominal_dt_s);
    level_table_rotated_ = level_table_rotated_ && flags_.rotation_active;
    if (gyrocompassing()) {
      if (p.after_gap || p.after_jump || table.unknown || before.unknown) gyrocompass_.interrupt();
      // A new chain starts at an exact angle only (after a hole the next
      // angles are inexact until the encoder samples are close again).
      const bool start_usable = gyrocompass_.chain_open() || !before.inexact;
      if (!table.unknown && !before.unknown && start_usable)
        gyrocompass_.add(gyro_rad_s, iv.start, iv.end, iv.length_s, !table.inexact, before.error_rad, table.error_rad);
    }
    if (alignment_done(nominal_dt_s)) {
      const LevelEstimate level = leveller_.estimate();
      const LevelAccuracy acc = level_accuracy(level);
      if (gyrocompassing()) {
        // North found: it is the heading reference from now on, with its own 1-sigma.
        const GyrocompassEstimate g = gyrocompass_.estimate(level.mean_f_d_m_s2, acc.total_deg * kDegToRad);
        heading_.known = flags_.heading_known = g.valid;
        if (g.valid) {
          heading_.deg = g.heading_deg;
          heading_.sigma_deg = g.sigma_deg;
        }
      }
      ahrs_.set_vehicle_attitude(C_d_n_from_level(level, heading_.deg), table.angles);
      // The filter starts no better than its floor: the levelling model knows
      // the accelerometers only (docs/estimator.md sec. 4.5).
      start_navigating(s.t_ns, acc.total_deg, heading_.sigma_deg,
                       std::max(acc.total_deg, s_.ekf.levelled_sigma_min_deg));
      if (ekf_on()) seed_filter_accel_bias(level);
    }
  } else if (state_ == NavState::kNavigating) {
    if (p.after_gap) {
      // The gyro missed the interval; the encoders did not. A slow vehicle
      // hardly turns in a gap, so carry its attitude across and let the
      // table angles give the IMU attitude at the start of this sample.
      const Mat3 C_d_n_before = ahrs_.C_d_n(last_table_);
      ahrs_.set_vehicle_attitude(C_d_n_before, iv.start);
    }
    const double dt_s = std::clamp(iv.length_s, 0.5 * nominal_dt_s, s_.gap_factor * nominal_dt_s);
    if (ekf_on()) gyro_rad_s = ekf_.corrected_gyro(gyro_rad_s);
    ahrs_.update(gyro_rad_s, dt_s);
    if (ekf_on()) ekf_step(gyro_rad_s, s.accel_m_s2, dt_s, table.angles);
  }
  last_imu_t_ns_ = s.t_ns;
  last_table_ = table.angles;
  last_table_unknown_ = table.unknown;
  last_table_inexact_ = table.inexact;
  last_table_error_rad_ = table.error_rad;
  if (state_ == NavState::kNavigating && !table.unknown) {
    last_known_table_ = table.angles;
    last_known_q_b_n_ = ahrs_.q_b_n();
  }
  if (++since_output_ < s_.output_decimation) return false;
  since_output_ = 0;
  fill_output(s, gyro_rad_s, iv, out);
  return true;
}

bool Navigator::alignment_done(double nominal_dt_s) {
  const double half_sample_s = 0.5 * nominal_dt_s;
  if (leveller_.averaged_s() < s_.level_window_s - half_sample_s) return false;
  if (!gyrocompassing()) return true;
  const double averaged_s = gyrocompass_.averaged_s();
  if (averaged_s >= s_.gyrocompass_budget_s - half_sample_s) return true;
  // The target is tested at whole cycles only, where the bias has decoupled.
  if (s_.gyrocompass_target_sigma_deg <= 0.0 || averaged_s < gyrocompass_next_check_s_ - half_sample_s) return false;
  gyrocompass_next_check_s_ += s_.level_window_s;
  return gyrocompass_estimate().sigma_deg <= s_.gyrocompass_target_sigma_deg;
}

void Navigator::seed_filter_accel_bias(const LevelEstimate& level) {
  // Below this the window's turns hardly separate the bias from the tilt
  // (alignment.hpp); the noise would grow by more than sqrt(2).
  constexpr double kMinBiasSeparation = 0.5;
  // The bias's 1-sigma is no better than this many times the tilt's floor
  // in acceleration (3.4 mg at 0.1 deg). With 1 the fault matrix's
  // levelling faults put records 1.003 x 3 sigma off though the bias was
  // right to 0.001 mg: a filter sure of its bias leaves the first turns'
  // unmodelled accelerations to the tilt. 2 left them at 0.85 x 3 sigma.
  constexpr double kFloorFactor = 2.0;
  const LevelBias bias = leveller_.accel_bias();
  const bool bias_separable =
      s_.level_whole_cycles && level_table_rotated_ && bias.bias_separation >= kMinBiasSeparation;
  if (!bias_separable) return;
  // The white noise over the window, and the floor (the same unmodelled
  // encoder and timing errors reach bias and tilt).
  const double noise_m_s2 = s_.accel_noise_m_s2_rthz / std::sqrt(level.averaged_s * bias.bias_separation);
  const double floor_m_s2 = kFloorFactor * s_.ekf.levelled_sigma_min_deg * kDegToRad * level.mean_f_d_m_s2.norm();
  ekf_.seed_accel_bias(bias.accel_bias_b_m_s2, std::hypot(noise_m_s2, floor_m_s2));
}

LevelAccuracy Navigator::level_accuracy(const LevelEstimate& level) const {
  // With the table held the bias stays in the tilt: the sigma says so.
  return expected_level_accuracy(s_.accel_noise_m_s2_rthz, s_.accel_bias_m_s2, level.averaged_s,
                                 s_.level_whole_cycles && level_table_rotated_, level_missing_s_);
}

GyrocompassEstimate Navigator::gyrocompass_estimate() const {
  // The same tilt sigma as the levelling that ends the alignment, so the
  // target is tested with the sigma the heading will be reported with.
  const LevelEstimate level = leveller_.estimate();
  return gyrocompass_.estimate(level.mean_f_d_m_s2, level_accuracy(level).total_deg * kDegToRad);
}

void Navigator::ekf_step(const Vec3& gyro_rad_s, const Vec3& accel_m_s2, double dt_s, const TableAngles& table) {
  const Mat3 C_b_n = ahrs_.q_b_n().toRotationMatrix();
  ekf_.accumulate(C_b_n, gyro_rad_s, accel_m_s2, dt_s);
  // The vehicle's own rate over the window (its attitude change, table
  // removed) times its forward axis (d is right-forward-up) is the
  // centripetal acceleration of a turn per m/s of forward speed. Its
  // attitude is needed at the window's two ends only, not every sample.
  if (!ekf_window_open_) {
    ekf_window_open_ = true;
    ekf_window_C_d_n_ = vehicle_dcm(C_b_n, s_.ahrs.C_b_r, table);
    ekf_window_table_ = table;
    ekf_window_s_ = 0.0;
  } else {
    ekf_window_s_ += dt_s;
  }
  if (!ekf_.window_full()) return;
  const Mat3 C_d_n = vehicle_dcm(C_b_n, s_.ahrs.C_b_r, table);
  const Eigen::AngleAxisd turn_n(C_d_n * ekf_window_C_d_n_.transpose());
  const Vec3 w_nd_n_rad_s = ekf_window_s_ > 0.0 ? Vec3(turn_n.axis() * (turn_n.angle() / ekf_window_s_)) : Vec3::Zero();
  const Vec3 turn_x_forward_n_rad_s = w_nd_n_rad_s.cross(C_d_n.col(1));
  ekf_window_open_ = false;

  // The table as a rate reference (docs/estimator.md sec. 4.6): a dwell at
  // which the vehicle rests, after the table turned since the last one,
  // measures what the gyro made of the turns.
  const bool rate_ref_on = s_.ekf.rate_ref_min_dwell_s > 0.0;
  const double still_rad =
      (s_.ekf.rate_ref_table_still_deg_s * ekf_window_s_ + s_.encoder_resolution_deg) * kDegToRad + 1e-9;
  const bool table_still = std::abs(table.outer_z_rad - ekf_window_table_.outer_z_rad) <= still_rad &&
                           std::abs(table.inner_y_rad - ekf_window_table_.inner_y_rad) <= still_rad;
  if (!table_still) {
    rest_dwell_s_ = 0.0;
    turned_since_clone_ = turned_since_clone_ || ekf_.clone_valid();
  } else {
    if (rest_dwell_s_ == 0.0) rest_dwell_start_C_d_n_ = ekf_window_C_d_n_;
    rest_dwell_s_ += ekf_window_s_;
  }
  const bool dwell_long_enough = table_still && rest_dwell_s_ >= s_.ekf.rate_ref_min_dwell_s - 1e-9;
  // The table hardly moved, so the gyro's scale factor and misalignment
  // hardly show over the dwell: what is left is the vehicle's creep and the
  // gyro's angle random walk.
  const double dwell_turned_rad = Eigen::AngleAxisd(rest_dwell_start_C_d_n_.transpose() * C_d_n).angle();
  const double rest_allowance_rad = s_.ekf.rate_ref_rest_gate_deg_s * kDegToRad * rest_dwell_s_ +
                                    3.0 * s_.gyro_noise_rad_s_rthz * std::sqrt(rest_dwell_s_);
  const bool vehicle_at_rest = rate_ref_on && dwell_long_enough && dwell_turned_rad <= rest_allowance_rad;
  const bool rate_ref_measured = vehicle_at_rest && turned_since_clone_ && ekf_.clone_valid();

  Vec3 phi_n_rad;
  const EkfVerdict verdict =
      ekf_.update(turn_x_forward_n_rad_s, flags_.rotation_active, rate_ref_measured ? &C_d_n : nullptr, phi_n_rad);
  switch (verdict.gravity) {
    case GravityVerdict::kUsed:
      ++counters_.gravity_updates;
      flags_.gravity_rejected = false;
      break;
    case GravityVerdict::kRejectedNorm:
      ++counters_.gravity_rejected_norm;
      flags_.gravity_rejected = true;
      break;
    case GravityVerdict::kRejectedChi2:
      ++counters_.gravity_rejected_chi2;
      flags_.gravity_rejected = true;
      break;
    case GravityVerdict::kFilterReset:
      // The covariance is no longer trustworthy, and with it the attitude.
      ++counters_.filter_resets;
      restart_alignment();
      return;
    case GravityVerdict::kNone:
      break;
  }
  if (verdict.rate_ref == RateRefVerdict::kUsed) ++counters_.rate_ref_updates;
  if (verdict.rate_ref == RateRefVerdict::kRejectedChi2) ++counters_.rate_ref_rejected;
  if (verdict.gravity == GravityVerdict::kUsed || verdict.rate_ref == RateRefVerdict::kUsed) ahrs_.correct(phi_n_rad);
  if (vehicle_at_rest) {
    // Each window of a rest moves the clone on: the measurement spans the
    // turns only, and the last rest before them.
    ekf_.clone_attitude(vehicle_dcm(ahrs_.q_b_n().toRotationMatrix(), s_.ahrs.C_b_r, table));
    turned_since_clone_ = false;
  } else if (dwell_long_enough) {
    ekf_.drop_clone();  // the vehicle turned while the table was still
    turned_since_clone_ = false;
  }
}

void Navigator::fill_output(const ImuSample& s, const Vec3& gyro_rad_s, const Interval& iv, NavOutput& out) const {
  out.t_ns = s.t_ns;
  out.state = state_;
  out.flags = flags_;
  out.counters = counters_;
  out.table = iv.end;

  // The attitude is that of the sample's end: the quaternion q_r_d from the
  // half gimbal angles there.
  const double chz = std::cos(0.5 * iv.end.outer_z_rad), shz = std::sin(0.5 * iv.end.outer_z_rad);
  const double chy = std::cos(0.5 * iv.end.inner_y_rad), shy = std::sin(0.5 * iv.end.inner_y_rad);
  Quat q_d_n;
  Mat3 C_d_n;
  // Gyrocompassing: the heading so far and its 1-sigma, published while
  // aligning once the fit has a whole cycle (before it, the bias is not
  // cancelled) and the levelling a whole window (the tilt turns the vertical
  // Earth rate into heading: a window just restarted has no tilt yet).
  GyrocompassEstimate north;
  const bool north_so_far = state_ == NavState::kAligning && gyrocompassing() && gyrocompass_.cycles() >= 1 &&
                            leveller_.averaged_s() >= s_.level_window_s - 0.5 / s_.imu_rate_hz;
  if (north_so_far) north = gyrocompass_estimate();
  if (state_ == NavState::kNavigating) {
    // q_r_d = qz(az) qy(ay); C_d_n = C_b_n C_b_d^T, i.e. q_d_n = q_b_n conj(q_r_d q_b_r).
    const Quat q_r_d(chz * chy, -shz * shy, chz * shy, shz * chy);
    q_d_n = ahrs_.q_b_n() * (q_r_d * q_b_r_).conjugate();
    C_d_n = q_d_n.toRotationMatrix();
  } else {
    // Provisional while levelling.
    C_d_n = C_d_n_from_level(leveller_.estimate(), north.valid ? north.heading_deg : heading_.deg);
    q_d_n = Quat(C_d_n);
  }
  // q and -q are the same attitude: publish the one with w >= 0.
  if (q_d_n.w() < 0.0) q_d_n.coeffs() = -q_d_n.coeffs();
  out.q_d_n = {q_d_n.w(), q_d_n.x(), q_d_n.y(), q_d_n.z()};
  const Attitude att = attitude_from_dcm(C_d_n);
  out.pitch_deg = att.pitch_deg;
  out.roll_deg = att.roll_deg;
  out.heading_deg = att.heading_deg;

  // Vehicle rate: gyro (calibrated) minus the table's own rate over the
  // interval (docs/design.md sec. 4.2), in d, minus Earth rate; specific
  // force in d. Both are the interval's means, so they go into d with the
  // table at mid-interval: the end's angles lag half a sample of the turn,
  // which turned them by up to 12 mrad (0.15 m/s^2 of a 1 g specific force,
  // 2.3e-3 rad/s of a swinging vehicle's rate at 4.9 rad/s and 200 Hz).
  const double rate_z = wrap_rad_pi(iv.end.outer_z_rad - iv.start.outer_z_rad) / iv.length_s;
  const double d_inner = wrap_rad_pi(iv.end.inner_y_rad - iv.start.inner_y_rad);
  const TableAngles mid = iv.mid();
  const double c_mid = std::cos(mid.inner_y_rad), s_mid = std::sin(mid.inner_y_rad);
  const Mat3 C_r_d_mid = C_r_d_from(std::cos(mid.outer_z_rad), std::sin(mid.outer_z_rad), c_mid, s_mid);
  const Mat3 C_b_d_mid = C_r_d_mid * s_.ahrs.C_b_r;
  const Vec3 w_dr_r(-s_mid * rate_z, d_inner / iv.length_s, c_mid * rate_z);  // Ry(mid)^T [0 0 rate_z] + [0 rate_y 0]
  const Vec3 w_id_d = C_b_d_mid * gyro_rad_s - C_r_d_mid * w_dr_r;
  const Vec3 w_nd_d = w_id_d - C_d_n.transpose() * w_ie_n_rad_s_;
  const Vec3 f_d = C_b_d_mid * s.accel_m_s2;
  for (std::size_t i = 0; i < 3; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    out.w_nd_d_rad_s[i] = w_nd_d[k];
    out.f_d_m_s2[i] = f_d[k];
    out.gyro_b_rad_s[i] = s.gyro_rad_s[k];
    out.accel_b_m_s2[i] = s.accel_m_s2[k];
  }
  to_array(ekf_.gyro_bias_rad_s(), out.gyro_bias_b_rad_s);
  to_array(ekf_.accel_bias_m_s2(), out.accel_bias_b_m_s2);
  out.sigma_deg = sigma_deg(static_cast<double>(s.t_ns - aligned_t_ns_) * kNsToS, C_d_n);
  // While gyrocompassing the heading is known as far as the fit has got: the
  // flag and the 1-sigma say so together (readers drop the heading while
  // heading_known is false, whatever its sigma).
  out.flags.gyrocompassing = state_ == NavState::kAligning && gyrocompassing();
  if (out.flags.gyrocompassing) {
    out.flags.heading_known = north.valid && !flags_.table_unknown;
    if (out.flags.heading_known) out.sigma_deg[2] = north.sigma_deg;
  }
}

std::array<double, 3> Navigator::sigma_deg(double since_align_s, const Mat3& C_d_n) const {
  constexpr double kUnknown = 180.0;  // before levelling nothing is known
  // Without the table angle the vehicle attitude is not known either.
  if (state_ != NavState::kNavigating || flags_.table_unknown) return {kUnknown, kUnknown, kUnknown};
  if (ekf_on()) {
    // The filter's covariance, mapped to the angles (docs/estimator.md sec. 5).
    // The encoders' count enters the vehicle attitude directly, beside it
    // (the paper's 2 deg budget below dwarfs it).
    const Vec3 sigma = ekf_.euler_sigma_rad(C_d_n) * kRadToDeg;
    const double q = std::hypot(s_.encoder_resolution_deg, table_angle_sigma_deg_);
    return {std::hypot(sigma.x(), q), std::hypot(sigma.y(), q), heading_.known ? std::hypot(sigma.z(), q) : kUnknown};
  }
  const double arw_deg = s_.gyro_noise_rad_s_rthz * std::sqrt(std::max(0.0, since_align_s)) * kRadToDeg;
  // With rotation the bias is modulated away and the scale-factor and
  // misalignment terms stay bounded; without it the bias integrates.
  double systematic_deg = s_.rotation_residual_deg;
  if (rotation_stopped_t_ns_ >= 0) {
    const double stopped_s = static_cast<double>(last_imu_t_ns_ - rotation_stopped_t_ns_) * kNsToS;
    systematic_deg += s_.gyro_bias_rad_s * std::max(0.0, stopped_s) * kRadToDeg;
  }
  const double tilt =
      std::sqrt(level_sigma_deg_ * level_sigma_deg_ + arw_deg * arw_deg + systematic_deg * systematic_deg +
                bridge_sigma_deg_ * bridge_sigma_deg_ + table_angle_sigma_deg_ * table_angle_sigma_deg_);
  // Without a heading reference (heading_known false, until set_heading) the
  // heading is a guess: its 1-sigma says so, as NavigatorSettings promises.
  const double heading =
      heading_.known
          ? std::sqrt(heading_.sigma_deg * heading_.sigma_deg + arw_deg * arw_deg + systematic_deg * systematic_deg +
                      bridge_sigma_deg_ * bridge_sigma_deg_ + table_angle_sigma_deg_ * table_angle_sigma_deg_)
          : kUnknown;
  return {tilt, tilt, heading};
}

}  // namespace rotahrs
