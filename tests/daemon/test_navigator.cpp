// The navigator against the simulator's truth: an ideal IMU and exact
// encoders on a rotating table give the vehicle attitude to encoder-timing
// accuracy; bad samples, gaps and clock jumps are counted and survived.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <limits>
#include <map>

#include "estimator/navigator.hpp"
#include "sensors/sim_rig.hpp"

using namespace rotahrs;

namespace {

constexpr double kImuRateHz = 200.0;
constexpr double kEncoderRateHz = 500.0;
constexpr std::int64_t kT0Ns = 1'000'000'000;  // monotonic clocks do not start at zero

const Attitude kTruth{2.0, -1.0, 30.0};
// |w_nd_d| of a static vehicle (truth 0), rad/s, over two cycles of 1 s
// steps: at worst the linear interpolation of the raised-cosine angle between
// 500 Hz encoder samples (measured 1.97e-3 while turning); its mean over the
// cycles cancels (measured 2.1e-8).
constexpr double kVehicleRateWorstBound = 5e-3;
constexpr double kVehicleRateMeanBound = 1e-6;

struct Feed {
  motor::Sequencer seq{motor::RotaryScheme::paper16(1.0)};  // 16 s cycle keeps the test short
  sensors::SimRig rig;
  double encoder_rate_hz = kEncoderRateHz;
  double encoder_late_s = 0.0;  // encoder stamps are this late
  // Encoder samples reach the navigator this much ahead of the IMU samples
  // (as when the estimator drains its rings in batches).
  double encoder_lead_s = 0.0;
  // Return false to drop the sample; may modify it.
  std::function<bool(ImuSample&)> imu_hook = [](ImuSample&) { return true; };
  // Sees every record with its time (s from the start).
  std::function<void(const NavOutput&, double)> on_output = [](const NavOutput&, double) {};
  Feed() : Feed(static_vehicle()) {}
  explicit Feed(const sensors::VehicleMotionSettings& m)
      : rig(sensors::RigSettings{}, sensors::VehicleMotion(m), sensors::table_following(seq)) {}
  static sensors::VehicleMotionSettings static_vehicle() {
    sensors::VehicleMotionSettings m;
    m.initial = kTruth;
    return m;
  }

  static std::int64_t ns(double t_s) { return kT0Ns + std::llround(t_s * 1e9); }

  // Runs [0, duration_s] through nav in time order; returns the worst
  // attitude error (deg) over records after check_from_s.
  double run(Navigator& nav, double duration_s, double check_from_s, NavOutput& last) {
    const double dt = 1.0 / kImuRateHz, de = 1.0 / encoder_rate_hz;
    double worst = 0.0;
    long k = 1, e = 0;
    while (static_cast<double>(k) * dt <= duration_s) {
      const double t_imu = static_cast<double>(k) * dt, t_enc = static_cast<double>(e) * de;
      if (t_enc <= t_imu + encoder_lead_s) {
        nav.add_encoder({ns(t_enc + encoder_late_s), rig.at(t_enc).table.angles});
        ++e;
      } else {
        const sensors::IdealImu ideal = rig.ideal_imu(t_imu - dt, t_imu);
        ImuSample s{ns(t_imu), ideal.gyro_rad_s, ideal.accel_m_s2};
        if (imu_hook(s)) nav.add_imu(s);
        ++k;
      }
      for (NavOutput out; nav.next(out);) {
        last = out;
        const double t_s = static_cast<double>(out.t_ns - kT0Ns) * 1e-9;
        on_output(out, t_s);
        if (t_s < check_from_s || out.state != NavState::kNavigating) continue;
        const Attitude truth = attitude_from_dcm(rig.at(t_s).C_d_n);
        worst = std::max({worst, std::abs(out.pitch_deg - truth.pitch_deg), std::abs(out.roll_deg - truth.roll_deg),
                          std::abs(wrap_deg_180(out.heading_deg - truth.heading_deg))});
      }
    }
    return worst;
  }
};

NavigatorSettings settings_for(const Feed& f) {
  NavigatorSettings s;
  s.imu_rate_hz = kImuRateHz;
  s.level_window_s = f.seq.cycle_s();
  s.heading_deg = kTruth.heading_deg;  // the heading source
  return s;
}

}  // namespace

TEST(Navigator, ErrorFreeRotatingRigMatchesTruth) {
  Feed f;
  Navigator nav(settings_for(f));
  NavOutput last;
  const double worst = f.run(nav, 3 * f.seq.cycle_s(), 0.0, last);
  EXPECT_EQ(last.state, NavState::kNavigating);
  EXPECT_TRUE(last.flags.aligned);
  EXPECT_LT(worst, 0.01);
  EXPECT_EQ(last.counters.rejected(), 0u);
  EXPECT_EQ(last.counters.gaps, 0u);
  // The vehicle is static: its rate (Earth rate removed) is zero, its specific force gravity.
  EXPECT_LT(std::abs(last.w_nd_d_rad_s[2]), 1e-4);
  EXPECT_NEAR(std::hypot(last.f_d_m_s2[0], last.f_d_m_s2[1], last.f_d_m_s2[2]), f.rig.gravity_m_s2(), 1e-9);
}

// The vehicle rate against the truth on every record, not only the last
// one: the vehicle is static, so w_nd_d (gyro minus the table's own rate
// minus the Earth rate) is zero whether the table turns (outer or inner
// axis, up to 180 deg/s) or rests. A sign or frame error in either term
// shows as twice that term: up to 2 pi rad/s for the table rate, a constant
// 1.46e-4 rad/s for the Earth rate (7.29e-5 rad/s), which the mean over the
// two cycles shows even under the interpolation error of the turns.
TEST(Navigator, VehicleRateIsZeroForAStaticVehicleWhileTheTableTurns) {
  Feed f;
  Navigator nav(settings_for(f));
  double worst = 0.0, sum[3] = {0.0, 0.0, 0.0};
  std::size_t records = 0, inner_turning = 0;
  f.on_output = [&](const NavOutput& out, double t_s) {
    if (out.state != NavState::kNavigating) return;
    worst = std::max(worst, std::hypot(out.w_nd_d_rad_s[0], out.w_nd_d_rad_s[1], out.w_nd_d_rad_s[2]));
    for (int i = 0; i < 3; ++i) sum[i] += out.w_nd_d_rad_s[i];
    ++records;
    if (std::abs(f.seq.at(t_s).inner_y_rate_rad_s) > 1.0) ++inner_turning;  // fast inner-axis turns were seen
  };
  NavOutput last;
  f.run(nav, 2 * f.seq.cycle_s(), 0.0, last);
  ASSERT_GT(records, 3000u);
  ASSERT_GT(inner_turning, 100u);
  const auto n = static_cast<double>(records);
  const double mean = std::hypot(sum[0] / n, sum[1] / n, sum[2] / n);
  std::printf("|w_nd_d| over %zu records: worst %.3g rad/s, mean %.3g rad/s\n", records, worst, mean);
  EXPECT_LT(worst, kVehicleRateWorstBound);
  EXPECT_LT(mean, kVehicleRateMeanBound);
}

// The table angles of each record (the encoders at the IMU sample's time)
// against the table's truth there. Linear interpolation between the two
// encoder samples around it is off by at most max|theta''| de^2 / 8 (the
// closed-form interpolation bound); a 180 deg raised-cosine step of T
// seconds has max|theta''| = 2 pi^2 / T^2. Extrapolating from a pair that
// does not bracket the time, one sample off, is off by up to 8 times that.
// The encoders run 20 ms (10 samples) ahead, so newer samples than the
// bracketing pair are there to be picked by mistake.
TEST(Navigator, TableAnglesAtEachImuSampleAreTheEncodersInterpolatedWithinTheClosedFormBound) {
  Feed f;
  f.encoder_lead_s = 0.02;
  Navigator nav(settings_for(f));
  const double step_s = 1.0, de = 1.0 / kEncoderRateHz;  // paper16(1.0): 1 s steps
  const double bound_rad = 2.0 * M_PI * M_PI / (step_s * step_s) * de * de / 8.0;
  double worst = 0.0;
  std::size_t records = 0;
  f.on_output = [&](const NavOutput& out, double t_s) {
    const TableAngles truth = f.seq.at(t_s).angles;
    worst = std::max({worst, std::abs(std::remainder(out.table.outer_z_rad - truth.outer_z_rad, 2.0 * M_PI)),
                      std::abs(std::remainder(out.table.inner_y_rad - truth.inner_y_rad, 2.0 * M_PI))});
    ++records;
  };
  NavOutput last;
  f.run(nav, f.seq.cycle_s(), 0.0, last);
  std::printf("table angle error over %zu records: worst %.3g rad, closed-form bound %.3g rad\n", records, worst,
              bound_rad);
  ASSERT_GT(records, 3000u);
  EXPECT_LE(worst, bound_rad * (1.0 + 1e-6));
}

// Every field of every navigating record against the simulator's truth, for
// a vehicle that swings its heading (+-15 deg at 0.1 Hz, up to 0.16 rad/s)
// and surges (0.5 m/s^2 after the levelling). An IMU sample is the mean over
// its interval, so the rate and specific force it gives are the truth at
// mid-interval (to (rate dt)^2 / 24), turned into d with the table where it
// was then: the table turns up to 4.9 rad/s, so the end-of-interval angles
// turned them by up to 12 mrad (measured: 2.3e-3 rad/s, 0.154 m/s^2). The
// encoders run at 5 kHz here so that their interpolation, which the rate
// divides by dt (2 x 9.9e-8 rad / 5 ms at 5 kHz; 2.0e-3 rad/s at 500 Hz, the
// static test), does not hide that. Bounds: about 3 x the measured 5.6e-6
// rad/s and 4.2e-4 m/s^2 (the interval mean's second-order term).
TEST(Navigator, EveryOutputFieldOfASwingingSurgingVehicleMatchesTheTruth) {
  sensors::VehicleMotionSettings m = Feed::static_vehicle();
  m.kind = sensors::VehicleMotionSettings::Kind::kSwing;
  // 5/64 Hz puts the levelling's end (16 s) at the swing's turning point,
  // heading 45 deg at rest, so the heading source (45) is right whatever
  // sample the alignment lands on; the rate peaks at 0.13 rad/s.
  m.swing_frequency_hz = 5.0 / 64.0;
  m.accel_waypoints = {{0.0, Vec3::Zero()},
                       {20.0, Vec3::Zero()},
                       {22.0, Vec3(0.0, 0.5, 0.0)},
                       {26.0, Vec3(0.0, 0.5, 0.0)},
                       {28.0, Vec3::Zero()}};
  const sensors::VehicleMotion truth(m);
  Feed f(m);
  f.encoder_rate_hz = 5000.0;
  NavigatorSettings ns = settings_for(f);
  ns.heading_deg = kTruth.heading_deg + m.swing_amplitude_deg;
  Navigator nav(ns);
  std::map<std::int64_t, ImuSample> fed;
  f.imu_hook = [&](ImuSample& s) {
    fed[s.t_ns] = s;
    return true;
  };
  const double dt = 1.0 / kImuRateHz;
  double worst_w = 0.0, worst_f = 0.0, worst_q = 0.0, worst_euler_q = 0.0, worst_over_sigma = 0.0;
  std::size_t records = 0, surging = 0, flagged = 0, raw_differs = 0;
  f.on_output = [&](const NavOutput& out, double t_s) {
    if (out.state != NavState::kNavigating) return;
    ++records;
    const double mid_s = t_s - 0.5 * dt;
    const sensors::RigState mid = f.rig.at(mid_s);
    const Vec3 w_truth = truth.at(mid_s).w_nd_d_rad_s;
    const Vec3 f_truth = mid.C_d_n.transpose() * (mid.a_imu_n_m_s2 + Vec3(0.0, 0.0, f.rig.gravity_m_s2()));
    if (mid.a_imu_n_m_s2.norm() > 0.1) ++surging;
    worst_w = std::max(worst_w, (Vec3(out.w_nd_d_rad_s[0], out.w_nd_d_rad_s[1], out.w_nd_d_rad_s[2]) - w_truth).norm());
    worst_f = std::max(worst_f, (Vec3(out.f_d_m_s2[0], out.f_d_m_s2[1], out.f_d_m_s2[2]) - f_truth).norm());
    // The quaternion: against the truth at the record's time, and the same
    // attitude as the published angles.
    const Quat q(out.q_d_n[0], out.q_d_n[1], out.q_d_n[2], out.q_d_n[3]);
    const Mat3 C_truth = f.rig.at(t_s).C_d_n;
    worst_q = std::max(worst_q, Eigen::AngleAxisd(C_truth.transpose() * q.toRotationMatrix()).angle() * kRadToDeg);
    const Attitude from_q = attitude_from_dcm(q.toRotationMatrix()), att = attitude_from_dcm(C_truth);
    worst_euler_q =
        std::max({worst_euler_q, std::abs(from_q.pitch_deg - out.pitch_deg), std::abs(from_q.roll_deg - out.roll_deg),
                  std::abs(wrap_deg_180(from_q.heading_deg - out.heading_deg))});
    const double err[3] = {out.pitch_deg - att.pitch_deg, out.roll_deg - att.roll_deg,
                           wrap_deg_180(out.heading_deg - att.heading_deg)};
    for (int i = 0; i < 3; ++i) worst_over_sigma = std::max(worst_over_sigma, std::abs(err[i]) / out.sigma_deg[i]);
    // The raw sample as fed (ideal, so the interval means), bit for bit.
    const ImuSample& in = fed.at(out.t_ns);
    for (int i = 0; i < 3; ++i)
      if (out.gyro_b_rad_s[i] != in.gyro_rad_s[i] || out.accel_b_m_s2[i] != in.accel_m_s2[i]) ++raw_differs;
    const NavFlags& g = out.flags;
    if (!g.aligned || !g.heading_known || g.imu_gap || g.clock_jump || g.encoder_extrapolated || g.sample_rejected ||
        g.table_unknown)
      ++flagged;
  };
  NavOutput last;
  f.run(nav, 2 * f.seq.cycle_s(), 0.0, last);
  std::printf(
      "over %zu records (%zu surging): |w_nd_d - truth| %.3g rad/s, |f_d - truth| %.3g m/s^2, attitude %.3g deg "
      "(q vs angles %.3g deg), worst |error| / sigma %.3g\n",
      records, surging, worst_w, worst_f, worst_q, worst_euler_q, worst_over_sigma);
  ASSERT_GT(records, 3000u);
  ASSERT_GT(surging, 500u);
  EXPECT_LT(worst_w, 2e-5);
  EXPECT_LT(worst_f, 1.5e-3);
  EXPECT_LT(worst_q, 1e-4);  // measured 1.1e-5 deg
  EXPECT_LT(worst_euler_q, 1e-9);
  EXPECT_LE(worst_over_sigma, 3.0);
  EXPECT_EQ(raw_differs, 0u);
  EXPECT_EQ(flagged, 0u);
}

TEST(Navigator, LevellingOverACycleGivesPitchAndRollFromGravity) {
  Feed f;
  Navigator nav(settings_for(f));
  NavOutput last;
  f.run(nav, f.seq.cycle_s() + 0.1, 0.0, last);
  ASSERT_EQ(last.state, NavState::kNavigating);
  EXPECT_NEAR(last.pitch_deg, kTruth.pitch_deg, 1e-3);
  EXPECT_NEAR(last.roll_deg, kTruth.roll_deg, 1e-3);
}

TEST(Navigator, EncoderDelayIsCompensated) {
  Feed compensated, ignored;
  compensated.encoder_late_s = ignored.encoder_late_s = 0.05;
  NavigatorSettings s = settings_for(compensated);
  s.max_encoder_wait_s = 0.1;
  s.encoder_delay_s = 0.05;
  Navigator nav_c(s);
  s.encoder_delay_s = 0.0;
  Navigator nav_i(s);
  NavOutput last;
  const double err_c = compensated.run(nav_c, 3 * compensated.seq.cycle_s(), 0.0, last);
  const double err_i = ignored.run(nav_i, 3 * ignored.seq.cycle_s(), 0.0, last);
  EXPECT_LT(err_c, 0.01);
  // 50 ms at up to 180 deg/s peak table rate: degrees of error when ignored.
  EXPECT_GT(err_i, 10 * err_c);
}

TEST(Navigator, BadSamplesAreRejectedAndCounted) {
  Feed f;
  NavigatorSettings s = settings_for(f);
  int n = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f.imu_hook = [&](ImuSample& x) {
    ++n;
    if (n % 500 == 1) x.gyro_rad_s.x() = nan;
    if (n % 500 == 2) x.accel_m_s2.z() = 2 * s.accel_range_m_s2;  // out of range
    if (n % 500 == 3) x.gyro_rad_s.y() = s.gyro_range_rad_s;      // saturated
    return true;
  };
  Navigator nav(s);
  NavOutput last;
  const double worst = f.run(nav, 2 * f.seq.cycle_s(), 0.0, last);
  const auto expected_each = static_cast<std::uint64_t>((n + 499) / 500);
  EXPECT_EQ(nav.counters().rejected_nonfinite, expected_each);
  EXPECT_EQ(nav.counters().rejected_out_of_range, expected_each);
  EXPECT_EQ(nav.counters().rejected_saturated, expected_each);
  EXPECT_EQ(nav.counters().imu_accepted, static_cast<std::uint64_t>(n) - 3 * expected_each);
  // A rejected sample is a tiny gap: the encoders bridge it.
  EXPECT_LT(worst, 0.05);
}

TEST(Navigator, GapIsBridgedWithTheEncoders) {
  Feed f;
  const double gap_from_s = f.seq.cycle_s() + 3.3, gap_to_s = gap_from_s + 0.4;  // mid-step, table turning
  f.imu_hook = [&](ImuSample& x) {
    const double t = static_cast<double>(x.t_ns - kT0Ns) * 1e-9;
    return t < gap_from_s || t > gap_to_s;
  };
  Navigator nav(settings_for(f));
  NavOutput last;
  const double worst = f.run(nav, 2 * f.seq.cycle_s(), 0.0, last);
  EXPECT_EQ(nav.counters().gaps, 1u);
  EXPECT_LT(worst, 0.02);
}

namespace {

// Levelling with a 5 mg accelerometer bias while the IMU loses the samples
// `lost` names: when the first navigating record came, the worst tilt error
// over the next 2 s against the truth, and the worst error / 1-sigma. The
// gyro terms of the paper's sigma are zeroed (the gyros are ideal), so the
// 1-sigma is the levelling's own.
struct LossyLevelling {
  double navigating_from_s = -1.0, worst_tilt_deg = 0.0, worst_ratio = 0.0, start_sigma_deg = 0.0;
  NavCounters counters;
};
LossyLevelling level_losing(const std::function<bool(double t_s, long n)>& lost) {
  Feed f;
  long n = 0;
  f.imu_hook = [&](ImuSample& x) {
    x.accel_m_s2 += Vec3(0.035, -0.03, 0.014);  // 4.9 mg in b: the table turns it through every direction
    return !lost(static_cast<double>(x.t_ns - kT0Ns) * 1e-9, ++n);
  };
  LossyLevelling r;
  f.on_output = [&](const NavOutput& out, double t_s) {
    if (out.state != NavState::kNavigating) return;
    if (r.navigating_from_s < 0.0) {
      r.navigating_from_s = t_s;
      r.start_sigma_deg = out.sigma_deg[0];
    }
    if (t_s > r.navigating_from_s + 2.0) return;
    const Attitude truth = attitude_from_dcm(f.rig.at(t_s).C_d_n);
    const double pitch_err = std::abs(out.pitch_deg - truth.pitch_deg),
                 roll_err = std::abs(out.roll_deg - truth.roll_deg);
    r.worst_tilt_deg = std::max({r.worst_tilt_deg, pitch_err, roll_err});
    r.worst_ratio = std::max({r.worst_ratio, pitch_err / out.sigma_deg[0], roll_err / out.sigma_deg[1]});
    r.counters = out.counters;
  };
  NavigatorSettings s = settings_for(f);
  s.rotation_residual_deg = 0.0;
  s.gyro_noise_rad_s_rthz = 0.0;
  Navigator nav(s);
  NavOutput last;
  f.run(nav, 3 * f.seq.cycle_s(), 0.0, last);
  return r;
}

}  // namespace

// Review finding: a levelling window that started over on every lost sample
// might never end on an IMU that drops samples. Lost time now grows the
// 1-sigma by the bias it leaves (2 x b x lost / averaged), and only past a
// quarter of the window starts it over.
TEST(Navigator, LevellingRidesOutLostSamplesWithAnHonestSigma) {
  const double cycle_s = motor::RotaryScheme::paper16(1.0).cycle_s();
  // Every tenth sample of the first cycle lost: 10 % of the window.
  const LossyLevelling dispersed = level_losing([&](double t_s, long n) { return t_s < cycle_s && n % 10 == 0; });
  EXPECT_EQ(dispersed.counters.level_restarts, 0u);
  EXPECT_GT(dispersed.counters.gaps, 100u);
  // The window runs on by the lost time, and no further.
  EXPECT_NEAR(dispersed.navigating_from_s, 1.1 * cycle_s, 0.05);
  // 2 x 4.9 mg x 10 %: up to 0.057 deg left, and the noise-free window says so.
  EXPECT_GT(dispersed.start_sigma_deg, 0.05);
  EXPECT_LE(dispersed.worst_ratio, 3.0);

  // 3 s lost at once mid-window: 19 %, most of three steps' bias left in.
  const LossyLevelling gap = level_losing([&](double t_s, long) { return t_s > 5.0 && t_s < 8.0; });
  EXPECT_EQ(gap.counters.level_restarts, 0u);
  EXPECT_NEAR(gap.navigating_from_s, cycle_s + 3.0, 0.05);
  // A real error to judge the sigma by: 7e-4 deg (levelled with the table at
  // mid-interval; at the end angle, its half-sample lag added to it).
  EXPECT_GT(gap.worst_tilt_deg, 3e-4);
  EXPECT_LE(gap.worst_ratio, 3.0);
}

TEST(Navigator, LevellingStartsOverWhenItLostMoreThanAQuarter) {
  const double cycle_s = motor::RotaryScheme::paper16(1.0).cycle_s();
  // 5 s of a 16 s window: over the quarter. The window starts over after it
  // and, whole again, cancels the bias.
  const LossyLevelling r = level_losing([&](double t_s, long) { return t_s > 5.0 && t_s < 10.0; });
  EXPECT_EQ(r.counters.level_restarts, 1u);
  EXPECT_NEAR(r.navigating_from_s, 10.0 + cycle_s, 0.05);
  EXPECT_LT(r.worst_tilt_deg, 1e-3);
}

TEST(Navigator, ClockJumpIsDetectedAndAbsorbed) {
  Feed f;
  const double jump_at_s = f.seq.cycle_s() + 5.0;
  f.imu_hook = [&](ImuSample& x) {
    if (static_cast<double>(x.t_ns - kT0Ns) * 1e-9 > jump_at_s) x.t_ns += 7'000'000'000;  // +7 s on the IMU clock only
    return true;
  };
  Navigator nav(settings_for(f));
  NavOutput last;
  const double worst = f.run(nav, 2 * f.seq.cycle_s(), 0.0, last);
  EXPECT_EQ(nav.counters().clock_jumps, 1u);
  EXPECT_EQ(nav.counters().gaps, 0u);
  EXPECT_LT(worst, 0.01);
  EXPECT_NEAR(static_cast<double>(last.t_ns - kT0Ns) * 1e-9, 2 * f.seq.cycle_s(), 0.01);
}

TEST(Navigator, DuplicateTimestampIsRejected) {
  Feed f;
  Navigator nav(settings_for(f));
  nav.add_encoder({Feed::ns(0.0), {}});
  const ImuSample s{Feed::ns(0.005), Vec3::Zero(), Vec3(0, 0, 9.8)};
  EXPECT_TRUE(nav.add_imu(s));
  EXPECT_FALSE(nav.add_imu(s));
  EXPECT_EQ(nav.counters().rejected_non_monotonic, 1u);
}

TEST(Navigator, SigmaGrowsWhenRotationStops) {
  Feed rotating, stopped;
  Navigator nav_r(settings_for(rotating)), nav_s(settings_for(stopped));
  const double stop_at_s = stopped.seq.cycle_s() + 1.0;
  stopped.imu_hook = [&](ImuSample& x) {
    if (static_cast<double>(x.t_ns - kT0Ns) * 1e-9 > stop_at_s) nav_s.set_rotation_active(false);
    return true;
  };
  NavOutput last_r, last_s;
  rotating.run(nav_r, stop_at_s + 60.0, 0.0, last_r);
  const double worst = stopped.run(nav_s, stop_at_s + 60.0, 0.0, last_s);
  EXPECT_FALSE(last_s.flags.rotation_active);
  EXPECT_TRUE(last_r.flags.rotation_active);
  // 60 s of unmodulated 15 deg/h bias: 0.25 deg more.
  EXPECT_NEAR(last_s.sigma_deg[0] - last_r.sigma_deg[0], 0.25, 0.01);
  EXPECT_GT(last_s.sigma_deg[2], last_r.sigma_deg[2]);
  EXPECT_LT(worst, 0.05);  // the ideal IMU has no bias: the attitude itself stays right
}

namespace {

// A table that rests, turns the outer gimbal 180 deg in 4 s, then at once
// the inner one -90 deg in 2 s (a plan switch at rest), then rests: the
// raised-cosine profile in closed form, angle = from + d (u - sin(2 pi u) / 2 pi)
// (docs/design.md sec. 5.3), acceleration d 2 pi sin(2 pi u) / T^2.
struct TwoTurns {
  struct Turn {
    double t0_s, duration_s, outer_rad, inner_rad;  // start, length, angles turned
  };
  std::array<Turn, 2> turns{{{1.0, 4.0, kPi, 0.0}, {5.0, 2.0, 0.0, -kPi / 2.0}}};

  TableAngles at(double t_s) const {
    TableAngles a;
    for (const Turn& r : turns) {
      const double u = std::clamp((t_s - r.t0_s) / r.duration_s, 0.0, 1.0);
      const double f = u - std::sin(2.0 * kPi * u) / (2.0 * kPi);
      a.outer_z_rad += f * r.outer_rad, a.inner_y_rad += f * r.inner_rad;
    }
    return a;
  }
  double peak_accel_rad_s2() const {
    double peak = 0.0;
    for (const Turn& r : turns)
      peak = std::max(
          peak, 2.0 * kPi * std::max(std::abs(r.outer_rad), std::abs(r.inner_rad)) / (r.duration_s * r.duration_s));
    return peak;
  }
  // Within margin_s of a turn's start or end: where the plan switches.
  bool near_switch(double t_s, double margin_s) const {
    for (const Turn& r : turns)
      if (std::abs(t_s - r.t0_s) <= margin_s || std::abs(t_s - (r.t0_s + r.duration_s)) <= margin_s) return true;
    return false;
  }
  static constexpr double kEndS = 8.0;
  // The motor's plan as the navigator is told it (TableStatus::commanded):
  // at rest until the first turn, each turn until the next, the last for good.
  TableSegment commanded(double t_s) const {
    TableSegment g;
    g.end_ns = Feed::ns(turns[0].t0_s);
    for (std::size_t i = 0; i < turns.size(); ++i) {
      if (t_s < turns[i].t0_s) break;
      const Turn& r = turns[i];
      g.t0_ns = Feed::ns(r.t0_s);
      g.end_ns = i + 1 < turns.size() ? Feed::ns(turns[i + 1].t0_s) : std::numeric_limits<std::int64_t>::max();
      g.duration_s = r.duration_s;
      g.from = at(r.t0_s);
      g.delta = {r.outer_rad, r.inner_rad};
    }
    return g;
  }
};

// Each IMU sample arrives before the encoder sample of its own tick (the
// motor thread not yet there), so its angles are a whole encoder interval
// past the newest one. Returns the worst |table angle - closed form| (deg)
// overall and near the switches; records_at_once counts the records that
// next() gave right after their sample's add_imu.
struct ExtrapolationRun {
  double worst_deg = 0.0, worst_near_switch_deg = 0.0;
  double worst_table_sigmas = 0.0;  // |table angle error| / the tilt's 1-sigma
  long records = 0, records_at_once = 0, flagged = 0;

  template <typename Truth>
  void judge(const NavOutput& out, const TwoTurns& table, const Truth& truth_at, bool at_once) {
    const double t_s = static_cast<double>(out.t_ns - kT0Ns) * 1e-9;
    const TableAngles truth = truth_at(t_s);
    const double err_deg = std::max(std::abs(out.table.outer_z_rad - truth.outer_z_rad),
                                    std::abs(out.table.inner_y_rad - truth.inner_y_rad)) *
                           kRadToDeg;
    worst_deg = std::max(worst_deg, err_deg);
    // The tilt's 1-sigma holds the table angle's (the ideal IMU's vehicle
    // attitude is not the point here: its gyro does not see the table turn).
    worst_table_sigmas = std::max(worst_table_sigmas, err_deg / out.sigma_deg[0]);
    if (table.near_switch(t_s, 0.05)) worst_near_switch_deg = std::max(worst_near_switch_deg, err_deg);
    ++records;
    records_at_once += at_once ? 1 : 0;
    flagged += out.flags.encoder_extrapolated ? 1 : 0;
  }
};
// told: each pass tells the navigator the commanded segment. stall_at_s:
// the table (and its encoders) stop there while the plan goes on.
ExtrapolationRun run_extrapolating(const NavigatorSettings& s, const TwoTurns& table, double rate_hz, bool told = false,
                                   double stall_at_s = 1e9) {
  Navigator nav(s);
  ExtrapolationRun r;
  const auto truth_at = [&](double t) { return table.at(std::min(t, stall_at_s)); };
  const auto check = [&](const NavOutput& out, bool at_once) { r.judge(out, table, truth_at, at_once); };
  const double dt = 1.0 / rate_hz;
  const Vec3 gravity(0.0, 0.0, 9.80665);  // the table angles are what is checked, not the attitude
  for (long k = 1; static_cast<double>(k) * dt <= TwoTurns::kEndS; ++k) {
    const double t = static_cast<double>(k) * dt;
    nav.set_table_status({true, 0, told ? table.commanded(t) : TableSegment{}});
    nav.add_imu({Feed::ns(t), Vec3::Zero(), gravity});
    NavOutput out;
    if (nav.next(out)) check(out, true);
    nav.add_encoder({Feed::ns(t), truth_at(t)});
    while (nav.next(out)) check(out, false);
  }
  return r;
}

NavigatorSettings extrapolation_settings(double rate_hz, double max_extrapolation_s) {
  NavigatorSettings s;
  s.imu_rate_hz = rate_hz;
  s.initial_attitude = InitialAttitude::kGiven;
  s.given_attitude = kTruth;
  s.max_encoder_extrapolation_s = max_extrapolation_s;
  return s;
}

// The tilt's 1-sigma then is the table angle's and the encoders' count alone.
void table_sigma_alone(NavigatorSettings& s) {
  s.rotation_residual_deg = 0.0;
  s.gyro_noise_rad_s_rthz = 0.0;
}

// The same, the table told to follow its plan exactly (the simulated one).
NavigatorSettings along_profile_settings(const TwoTurns& table, double rate_hz, double max_extrapolation_s) {
  NavigatorSettings s = extrapolation_settings(rate_hz, max_extrapolation_s);
  s.table_tracking_deg = 0.0;
  s.table_accel_max_rad_s2 = table.peak_accel_rad_s2();
  return s;
}

}  // namespace

TEST(Navigator, ExtrapolatesTheTableAtOnceWithinTheProfilesBound) {
  const TwoTurns table;
  for (const double rate_hz : {200.0, 1000.0}) {
    SCOPED_TRACE(rate_hz);
    const double dt = 1.0 / rate_hz;
    const ExtrapolationRun r = run_extrapolating(extrapolation_settings(rate_hz, 1.5 * dt), table, rate_hz);
    const auto samples = std::lround(TwoTurns::kEndS * rate_hz);
    EXPECT_EQ(r.records, samples);
    EXPECT_EQ(r.records_at_once, samples - 2);  // the first two samples have no encoder pair yet
    EXPECT_EQ(r.flagged, 0);
    // Linear extrapolation a horizon h = dt past a pair dt apart is off by at
    // most a h (h + dt) / 2 = a dt^2 at the peak acceleration a.
    const double bound_deg = table.peak_accel_rad_s2() * dt * dt * kRadToDeg;
    std::cout << "[ extrapolation ] " << rate_hz << " Hz: worst " << r.worst_deg << " deg (bound " << bound_deg
              << "), within 50 ms of a switch " << r.worst_near_switch_deg << " deg\n";
    EXPECT_LE(r.worst_deg, bound_deg * (1.0 + 1e-6));
    EXPECT_GE(r.worst_deg, 0.5 * bound_deg);  // the bound is the error's size, not a loose ceiling
    // Where a turn starts or ends the acceleration is small: the 0.001 deg.
    EXPECT_LE(r.worst_near_switch_deg, 0.001);
  }
}

// Along the commanded profile the angle a whole encoder interval past the
// newest sample is exact (the simulated table follows its plan), so the
// configured horizon is not cut to the acceleration: every sample at once,
// mid-turn as at a switch, 1 kHz as 200 Hz.
TEST(Navigator, AlongTheCommandedProfileEverySampleIsExtrapolatedAtOnceAndExact) {
  const TwoTurns table;
  for (const double rate_hz : {200.0, 1000.0}) {
    SCOPED_TRACE(rate_hz);
    const double dt = 1.0 / rate_hz;
    NavigatorSettings s = along_profile_settings(table, rate_hz, 1.5 * dt);
    const ExtrapolationRun r = run_extrapolating(s, table, rate_hz, true);
    const auto samples = std::lround(TwoTurns::kEndS * rate_hz);
    EXPECT_EQ(r.records, samples);
    EXPECT_EQ(r.records_at_once, samples - 2);
    EXPECT_EQ(r.flagged, 0);
    std::cout << "[ extrapolation ] along the profile, " << rate_hz << " Hz: worst " << r.worst_deg << " deg\n";
    EXPECT_LE(r.worst_deg, 1e-9);
    // Without the profile the acceleration cuts the horizon: the samples wait.
    s.table_tracking_deg = -1.0;
    EXPECT_LT(run_extrapolating(s, table, rate_hz, true).records_at_once, samples / 2);
  }
}

// The same with the table stalling mid-turn (at 90 deg/s) just after an
// encoder sample: the samples before the next one take the plan's angle,
// up to 0.45 deg off at 200 Hz, and their 1-sigma covers what the table
// may have failed to do since the newest sample (|error| <= 3 sigma).
TEST(Navigator, AlongTheCommandedProfileAStallSinceTheNewestEncoderSampleIsInTheSigma) {
  const TwoTurns table;
  for (const double rate_hz : {200.0, 1000.0}) {
    SCOPED_TRACE(rate_hz);
    const double dt = 1.0 / rate_hz;
    NavigatorSettings s = along_profile_settings(table, rate_hz, 1.5 * dt);
    table_sigma_alone(s);
    const ExtrapolationRun r = run_extrapolating(s, table, rate_hz, true, 3.0 + 0.1 * dt);
    std::cout << "[ extrapolation ] stall after the newest encoder sample, " << rate_hz << " Hz: worst " << r.worst_deg
              << " deg, " << r.worst_table_sigmas << " sigma\n";
    EXPECT_GT(r.worst_deg, 0.5 * (kPi / 2.0) * dt * kRadToDeg) << "the stall is about a rate x period off";
    EXPECT_LE(r.worst_table_sigmas, 3.0);
  }
}

namespace {

// The daemon's motor loop reads the encoders lead_s before each IMU sample
// (motor.follow_imu): each encoder sample is there when its IMU sample
// comes. The table follows the plan, or stops at stall_at_s while the plan
// goes on. Every record is judged against the truth.
ExtrapolationRun run_just_past(const TwoTurns& plan, double rate_hz, double lead_s, double tracking_deg,
                               double stall_at_s = 1e9) {
  NavigatorSettings s = along_profile_settings(plan, rate_hz, 0.0);  // the daemon's default: no extrapolation
  s.table_tracking_deg = tracking_deg;
  s.encoder_resolution_deg = 0.03;
  table_sigma_alone(s);
  Navigator nav(s);
  const auto truth = [&](double t) { return plan.at(std::min(t, stall_at_s)); };
  ExtrapolationRun r;
  // At once: the record of the IMU sample just added, made by that add.
  const auto check = [&](const NavOutput& out, std::int64_t newest_imu_t_ns) {
    r.judge(out, plan, truth, out.t_ns == newest_imu_t_ns);
  };
  const double dt = 1.0 / rate_hz;
  for (long k = 1; static_cast<double>(k) * dt <= TwoTurns::kEndS; ++k) {
    const double t = static_cast<double>(k) * dt;
    nav.set_table_status({true, 0, plan.commanded(t)});
    nav.add_encoder({Feed::ns(t - lead_s), truth(t - lead_s)});
    nav.add_imu({Feed::ns(t), Vec3::Zero(), Vec3(0.0, 0.0, 9.80665)});
    NavOutput out;
    while (nav.next(out)) check(out, Feed::ns(t));
  }
  return r;
}

}  // namespace

// 10 us past the newest encoder sample an angle is exact whatever the
// table did (twice its top rate times that is within a count), so no sample
// waits and none is flagged, on a real table (0.1 deg tracking) as on the
// simulated one; a table that stalls just after an encoder sample is off
// by less than a count, inside the 1-sigma. 1 ms past, a sample waits.
TEST(Navigator, JustPastTheNewestEncoderSampleNoSampleWaitsAndEveryAngleIsExact) {
  const TwoTurns plan;
  for (const double rate_hz : {200.0, 1000.0})
    for (const double tracking_deg : {0.0, 0.1}) {
      SCOPED_TRACE(testing::Message() << rate_hz << " Hz, tracking " << tracking_deg << " deg");
      const auto samples = std::lround(TwoTurns::kEndS * rate_hz);
      const ExtrapolationRun r = run_just_past(plan, rate_hz, 10e-6, tracking_deg);
      EXPECT_EQ(r.records, samples);
      // Before the first turn neither the plan nor the encoders give the table's rate.
      EXPECT_GE(r.records_at_once, samples - std::lround(plan.turns[0].t0_s * rate_hz));
      EXPECT_EQ(r.flagged, 0);
      EXPECT_LE(r.worst_deg, 1e-9);
      // At 3 s the table turns its fastest (90 deg/s); it stops 1 us after
      // that sample's encoder sample, 9 us before the sample.
      const ExtrapolationRun stalled = run_just_past(plan, rate_hz, 10e-6, tracking_deg, 3.0 - 9e-6);
      std::cout << "[ just past ] " << rate_hz << " Hz, tracking " << tracking_deg << ": at once " << r.records_at_once
                << " of " << samples << "; stalled 1 us after an encoder sample: worst " << stalled.worst_deg
                << " deg, " << stalled.worst_table_sigmas << " sigma\n";
      EXPECT_GT(stalled.worst_deg, 0.5 * (kPi / 2.0) * 9e-6 * kRadToDeg) << "the stall shows";
      EXPECT_LE(stalled.worst_table_sigmas, 3.0);
      EXPECT_LE(stalled.worst_deg, 0.03);
      EXPECT_EQ(run_just_past(plan, rate_hz, 1e-3, tracking_deg).records_at_once, 0);
    }
}

TEST(Navigator, HoldsASampleForItsEncoderAngleBeyondTheExtrapolationBound) {
  const TwoTurns table;
  const double rate_hz = 200.0, dt = 1.0 / rate_hz;
  // The newest encoder sample is a whole interval behind: beyond 0.8 dt, so every sample waits for its own.
  const ExtrapolationRun r = run_extrapolating(extrapolation_settings(rate_hz, 0.8 * dt), table, rate_hz);
  EXPECT_EQ(r.records, std::lround(TwoTurns::kEndS * rate_hz));
  EXPECT_EQ(r.records_at_once, 0);
  EXPECT_EQ(r.flagged, 0);
  EXPECT_LT(r.worst_deg, 1e-9);  // the encoder sample is at the IMU time itself
}

namespace {

// Encoder samples at a quarter of the IMU rate, each stamped up to 3 ms late
// (a motor thread's wake-up under load), the angles read at the stamp; the
// navigator told the commanded segment each pass, or not. stall_at_s: the
// table stops there (its encoders hold) while the plan goes on. Returns the
// worst |table angle - truth| (deg) and the records.
struct SparseRun {
  double worst_deg = 0.0;
  double worst_after_stall_deg = 0.0;  // from 30 ms after the stall (the samples around it are past)
  long records = 0;
};
SparseRun run_sparse_late_encoders(const TwoTurns& plan, bool told, double stall_at_s = 1e9) {
  constexpr double kRateHz = 200.0;
  NavigatorSettings s = extrapolation_settings(kRateHz, 0.0);
  s.table_tracking_deg = told ? 0.0 : -1.0;
  s.table_accel_max_rad_s2 = plan.peak_accel_rad_s2();
  s.max_encoder_interval_s = 0.1;
  Navigator nav(s);
  const auto truth = [&](double t) { return plan.at(std::min(t, stall_at_s)); };
  SparseRun r;
  const auto check = [&](const NavOutput& out) {
    const double t_s = static_cast<double>(out.t_ns - kT0Ns) * 1e-9;
    const TableAngles want = truth(t_s);
    const double err_deg = std::max(std::abs(out.table.outer_z_rad - want.outer_z_rad),
                                    std::abs(out.table.inner_y_rad - want.inner_y_rad)) *
                           kRadToDeg;
    r.worst_deg = std::max(r.worst_deg, err_deg);
    if (t_s > stall_at_s + 0.03) r.worst_after_stall_deg = std::max(r.worst_after_stall_deg, err_deg);
    ++r.records;
  };
  std::uint64_t state = 7;
  const auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  const double dt = 1.0 / kRateHz;
  nav.add_encoder({Feed::ns(0.0), truth(0.0)});
  for (long k = 1; static_cast<double>(k) * dt <= TwoTurns::kEndS; ++k) {
    const double t = static_cast<double>(k) * dt;
    nav.set_table_status({true, 0, told ? plan.commanded(t) : TableSegment{}});
    nav.add_imu({Feed::ns(t), Vec3::Zero(), Vec3(0.0, 0.0, 9.80665)});
    if (k % 4 == 0) {
      const std::int64_t t_enc_ns = Feed::ns(t + 0.003 * uniform());
      nav.add_encoder({t_enc_ns, truth(static_cast<double>(t_enc_ns - kT0Ns) * 1e-9)});
    }
    for (NavOutput out; nav.next(out);) check(out);
  }
  return r;
}

}  // namespace

// Issue 15's table angle at the IMU time, within 0.001 deg of the closed
// form at the start and end of a turn, on a switch of plan and mid-turn,
// from encoder samples 20 ms apart and up to 3 ms late: the commanded
// profile carries the table's acceleration between them, where the line
// through them is off by up to 2.47 rad/s^2 x (20 ms)^2 / 8 = 0.007 deg.
TEST(Navigator, AlongTheCommandedProfileTheTableAngleIsExactBetweenSparseLateEncoderSamples) {
  const TwoTurns plan;
  const SparseRun along = run_sparse_late_encoders(plan, true);
  const SparseRun line = run_sparse_late_encoders(plan, false);
  std::cout << "[ table angle ] along the profile: worst " << along.worst_deg
            << " deg; the encoders' line: " << line.worst_deg << " deg\n";
  EXPECT_EQ(along.records, std::lround(TwoTurns::kEndS * 200.0));
  EXPECT_LE(along.worst_deg, 0.001);
  EXPECT_GT(line.worst_deg, 0.003) << "the test would not see a navigator that ignores the profile";
}

// A table that stops mid-turn (a stall, at 90 deg/s) while its plan goes
// on: the encoders leave the profile, and the angles are theirs, not the
// plan's (which runs 90 deg further by the end of the turn). The samples
// around the stop are off as the line through them is (the stop is a
// kink, rate x spacing / 4 at worst); after them the still samples are exact.
TEST(Navigator, ATableThatLeavesItsCommandedProfileIsTakenFromItsEncoders) {
  const TwoTurns plan;
  const SparseRun along = run_sparse_late_encoders(plan, true, 3.0);
  const SparseRun line = run_sparse_late_encoders(plan, false, 3.0);
  std::cout << "[ table angle ] stalled at 3 s: worst " << along.worst_deg << " deg (the encoders' line "
            << line.worst_deg << "), after it " << along.worst_after_stall_deg << " deg\n";
  EXPECT_EQ(along.records, std::lround(TwoTurns::kEndS * 200.0));
  EXPECT_LE(along.worst_deg, line.worst_deg + 1e-9);
  EXPECT_LE(along.worst_after_stall_deg, 1e-9);
}

TEST(Navigator, APairAcrossAHoleInTheEncodersWaitsInsteadOfMakingTheTableUnknown) {
  const double rate_hz = 200.0, dt = 1.0 / rate_hz;
  Navigator nav(extrapolation_settings(rate_hz, 1.5 * dt));
  const TableAngles still{0.3, -0.2};
  // The newest encoder sample is one interval back, the one before it 0.2 s
  // further (a hole longer than max_encoder_interval_s).
  nav.add_encoder({Feed::ns(0.0), still});
  nav.add_encoder({Feed::ns(0.2), still});
  nav.add_imu({Feed::ns(0.2 + dt), Vec3::Zero(), Vec3(0.0, 0.0, 9.80665)});
  NavOutput out;
  EXPECT_FALSE(nav.next(out));
  nav.add_encoder({Feed::ns(0.2 + 2 * dt), still});
  ASSERT_TRUE(nav.next(out));
  EXPECT_FALSE(out.flags.table_unknown);
  EXPECT_FALSE(out.flags.encoder_extrapolated);
  EXPECT_EQ(out.table.outer_z_rad, still.outer_z_rad);
  EXPECT_EQ(out.table.inner_y_rad, still.inner_y_rad);
}

TEST(Navigator, ACloseQuantisedPairIsNotExtrapolatedFrom) {
  // A late motor tick catching up puts two encoder samples microseconds
  // apart; quantised to the same count they make a flat line. Extrapolated
  // 5 ms past it while the table turns at 44 deg/s, the angle was 0.22 deg
  // off with a bound that said exact (a recorded daemon run under load).
  const double rate_hz = 200.0, dt = 1.0 / rate_hz;
  NavigatorSettings s = extrapolation_settings(rate_hz, 1.5 * dt);
  s.encoder_resolution_deg = 0.03;
  Navigator nav(s);
  const double rate_rad_s = 44.0 * kDegToRad, q = 0.03 * kDegToRad;
  const auto at = [&](double t) {
    return TableAngles{0.0, std::round((0.5 + rate_rad_s * t) / q) * q};  // quantised, off a count boundary
  };
  nav.add_encoder({Feed::ns(0.0), at(0.0)});
  nav.add_encoder({Feed::ns(dt), at(dt)});
  nav.add_encoder({Feed::ns(dt + 10e-6), at(dt + 10e-6)});
  ASSERT_EQ(at(dt).inner_y_rad, at(dt + 10e-6).inner_y_rad) << "the close pair is one count";
  nav.add_imu({Feed::ns(2.0 * dt), Vec3(0.0, rate_rad_s, 0.0), Vec3(0.0, 0.0, 9.80665)});
  NavOutput out;
  EXPECT_FALSE(nav.next(out)) << "it waits for the encoder sample after it";
  nav.add_encoder({Feed::ns(2.0 * dt), at(2.0 * dt)});
  ASSERT_TRUE(nav.next(out));
  EXPECT_FALSE(out.flags.encoder_extrapolated);
  EXPECT_NEAR(out.table.inner_y_rad, 0.5 + rate_rad_s * 2.0 * dt, q);
}
