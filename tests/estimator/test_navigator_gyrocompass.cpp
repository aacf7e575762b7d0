// The Navigator aligning by gyrocompass (NavigatorSettings::heading_source),
// on the simulated rig (truth from its kinematics): it levels, finds north
// within 3 sigma of the truth, and navigates on with that heading and its
// 1-sigma, for both filters; settings it cannot work with are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "estimator/navigator.hpp"
#include "sensors/error_model.hpp"
#include "sensors/sim_rig.hpp"

using namespace rotahrs;

namespace {

constexpr double kRateHz = 100.0;
constexpr std::int64_t kT0Ns = 1'000'000'000;
const Attitude kTruth{1.5, -2.0, 233.0};
const motor::RotaryScheme kScheme = motor::RotaryScheme::paper16(1.0);  // 16 s cycle

NavigatorSettings gyrocompass_settings(FilterKind filter) {
  NavigatorSettings s;
  s.imu_rate_hz = kRateHz;
  s.filter = filter;
  s.initial_attitude = InitialAttitude::kLevel;
  s.level_window_s = kScheme.cycle_s();
  s.heading_source = InitialHeading::kGyrocompass;
  s.heading_known = false;
  s.gyrocompass_budget_s = 8 * kScheme.cycle_s();
  s.gyro_noise_rad_s_rthz = 1e-5;
  s.rotation_residual_deg = 0.0;  // the paper model's heading 1-sigma is then the gyrocompass's and the ARW since
  s.ahrs.strapdown.latitude_deg = 30.0;
  s.table_accel_max_rad_s2 = kScheme.accel_max_rad_s2();
  return s;
}

// No encoder samples at t (a motor thread late under load); none by default.
using EncoderHole = bool (*)(double t_s);
bool no_hole(double) { return false; }

struct Result {
  bool navigating = false;
  double aligned_at_s = 0.0;
  double heading_error_deg = 0.0, heading_sigma_deg = 0.0;  // first navigating record
  bool heading_known = false;
  double sigma_while_aligning_deg = 0.0;   // the last aligning record's heading 1-sigma
  double first_sigma_aligning_deg = -1.0;  // ... and the first's
  bool restarted = false;                  // start_gyrocompass() was called
  long aligning_known = 0;                 // aligning records with the heading known (the fit so far) ...
  long aligning_beyond_3_sigma = 0;        // ... of which off the truth by more than 3 of their 1-sigma
};

// restart_at_s >= 0: start_gyrocompass() then (the command), and the result
// is the alignment after it.
Result run(const NavigatorSettings& s, const Vec3& gyro_bias, double gyro_noise, double duration_s,
           double restart_at_s = -1.0, EncoderHole hole = no_hole) {
  sensors::VehicleMotionSettings at_rest;
  at_rest.initial = kTruth;
  const sensors::SimRig rig(sensors::RigSettings{}, sensors::VehicleMotion(at_rest),
                            sensors::table_following(motor::Sequencer(kScheme)));
  sensors::TriadErrorSettings gs;
  gs.bias = gyro_bias;
  gs.noise_density = gyro_noise;
  sensors::TriadErrorModel gyro(gs, 5);
  Navigator nav(s);
  const double dt = 1.0 / kRateHz;
  auto ns = [](double t) { return kT0Ns + std::llround(t * 1e9); };
  nav.add_encoder({ns(0.0), rig.at(0.0).table.angles});
  Result r;
  for (long k = 1; static_cast<double>(k) * dt <= duration_s; ++k) {
    const double t = static_cast<double>(k) * dt;
    if (restart_at_s >= 0.0 && t >= restart_at_s && t < restart_at_s + dt) {
      EXPECT_TRUE(r.navigating) << "navigating before the command";
      EXPECT_EQ(nav.start_gyrocompass(), nullptr);
      r = Result{};
      r.restarted = true;
    }
    if (!hole(t)) nav.add_encoder({ns(t), rig.at(t).table.angles});
    const sensors::IdealImu ideal = rig.ideal_imu(t - dt, t);
    nav.add_imu({ns(t), gyro.apply(ideal.gyro_rad_s, dt), ideal.accel_m_s2});
    for (NavOutput out; nav.next(out);) {
      if (out.state == NavState::kAligning && (restart_at_s < 0.0 || r.restarted)) {
        r.sigma_while_aligning_deg = out.sigma_deg[2];
        if (r.first_sigma_aligning_deg < 0.0) r.first_sigma_aligning_deg = out.sigma_deg[2];
        // The method, while aligning; the heading so far is known once the fit has a 1-sigma.
        EXPECT_TRUE(out.flags.gyrocompassing);
        EXPECT_EQ(out.flags.heading_known, out.sigma_deg[2] < 180.0);
        if (out.flags.heading_known) {
          ++r.aligning_known;
          const Attitude truth = attitude_from_dcm(rig.at(t).C_d_n);
          if (std::abs(wrap_deg_180(out.heading_deg - truth.heading_deg)) > 3.0 * out.sigma_deg[2])
            ++r.aligning_beyond_3_sigma;
        }
      }
      if (out.state == NavState::kNavigating) {
        EXPECT_FALSE(out.flags.gyrocompassing);
      }
      if (out.state != NavState::kNavigating || r.navigating) continue;
      r.navigating = true;
      r.aligned_at_s = static_cast<double>(out.t_ns - kT0Ns) * 1e-9;
      const Attitude truth = attitude_from_dcm(rig.at(r.aligned_at_s).C_d_n);
      r.heading_error_deg = wrap_deg_180(out.heading_deg - truth.heading_deg);
      r.heading_sigma_deg = out.sigma_deg[2];
      r.heading_known = out.flags.heading_known;
    }
  }
  // What aligning publishes as known must be as right as it says.
  EXPECT_EQ(r.aligning_beyond_3_sigma, 0) << "of " << r.aligning_known << " aligning records with a heading";
  return r;
}

}  // namespace

TEST(NavigatorGyrocompass, FindsNorthWithinThreeSigmaAndCarriesTheSigmaIntoNavigation) {
  const Vec3 bias = Vec3(12.0, -9.0, 15.0) * kDegPerHourToRadPerSec;
  for (const FilterKind filter : {FilterKind::kPaper, FilterKind::kEkf}) {
    SCOPED_TRACE(to_string(filter));
    const NavigatorSettings s = gyrocompass_settings(filter);
    const double noise = 1e-5;  // rad/s/sqrt(Hz): a low-noise gyro
    const Result r = run(s, bias, noise, s.gyrocompass_budget_s + 2.0);
    ASSERT_TRUE(r.navigating);
    EXPECT_NEAR(r.aligned_at_s, s.gyrocompass_budget_s, 0.02);  // the whole budget, no target
    EXPECT_TRUE(r.heading_known);
    // While aligning it publishes the fit so far: unknown at first, near the
    // end close to the final 1-sigma (one sample less).
    EXPECT_EQ(r.first_sigma_aligning_deg, 180.0);
    EXPECT_NEAR(r.sigma_while_aligning_deg, r.heading_sigma_deg, 0.25 * r.heading_sigma_deg);
    EXPECT_GT(r.aligning_known, 0);
    const double limit = gyrocompass_limit_deg(noise, 30.0, s.gyrocompass_budget_s);
    // The sigma comes from the scatter of the 8 cycles' Earth rates (21
    // degrees of freedom: the noise to ~15 %, 1-sigma).
    EXPECT_NEAR(r.heading_sigma_deg / limit, 1.0, 0.35);
    EXPECT_LT(std::abs(r.heading_error_deg), 3.0 * r.heading_sigma_deg);
  }
}

// Holes in the encoder samples, as a motor thread starved under load leaves
// them, mid-turn: 60 ms ones (the angles across them interpolated, off by
// up to 0.5 deg) and 150 ms ones (unknown). The fit telescopes the angle
// errors from one interval to the next; it must chain across the first and
// start afresh at an exact angle after the second, not take or drop parts of
// either (leaving a whole hole's angle error in the sum, where the Earth
// turns the vehicle by 0.03 deg per second only).
TEST(NavigatorGyrocompass, HolesInTheEncoderSamplesMidTurnLeaveNorthWithinItsSigma) {
  const Vec3 bias = Vec3(12.0, -9.0, 15.0) * kDegPerHourToRadPerSec;
  const NavigatorSettings s = gyrocompass_settings(FilterKind::kEkf);
  const double noise = 1e-7;  // a quiet gyro: the holes' errors stand out
  const Result clean = run(s, bias, noise, s.gyrocompass_budget_s + 2.0);
  // Every 2.3 s, so they fall at every phase of the 1 s turns.
  const EncoderHole holes = [](double t) {
    const double phase = std::fmod(t, 2.3);
    const bool long_one = std::fmod(t, 4.6) >= 2.3;
    return phase >= 1.0 && phase < 1.0 + (long_one ? 0.15 : 0.06);
  };
  const Result r = run(s, bias, noise, s.gyrocompass_budget_s + 10.0, -1.0, holes);
  ASSERT_TRUE(clean.navigating);
  ASSERT_TRUE(r.navigating);
  EXPECT_TRUE(r.heading_known);
  EXPECT_LT(std::abs(r.heading_error_deg), 3.0 * r.heading_sigma_deg);
  // And near what it is without them: the holes cost averaging time, and
  // the levelling counts their samples as lost (its tilt 1-sigma grows,
  // and with it the heading's). Taking the intervals around the holes one
  // by one gave 125 deg off at a 1-sigma of 29 deg.
  EXPECT_LT(std::abs(r.heading_error_deg), 3.0 * clean.heading_sigma_deg);
  EXPECT_LT(r.heading_sigma_deg, 3.0 * clean.heading_sigma_deg);
  std::printf("heading error %.4f sigma %.4f; without holes %.4f sigma %.4f deg\n", r.heading_error_deg,
              r.heading_sigma_deg, clean.heading_error_deg, clean.heading_sigma_deg);
}

// The gyrocompass command: a navigator started with a wrong given heading
// (40 deg off) finds north again from the Earth rate, for both filters.
TEST(NavigatorGyrocompass, StartedWhileNavigatingItFindsNorthAgain) {
  const Vec3 bias = Vec3(12.0, -9.0, 15.0) * kDegPerHourToRadPerSec;
  for (const FilterKind filter : {FilterKind::kPaper, FilterKind::kEkf}) {
    SCOPED_TRACE(to_string(filter));
    NavigatorSettings s = gyrocompass_settings(filter);
    s.heading_source = InitialHeading::kGiven;
    s.heading_known = true;
    s.heading_deg = kTruth.heading_deg + 40.0;
    const double restart_s = 2 * kScheme.cycle_s() + 3.3;  // mid-step, the table turning
    const Result r = run(s, bias, 1e-5, restart_s + s.gyrocompass_budget_s + kScheme.cycle_s() + 2.0, restart_s);
    ASSERT_TRUE(r.restarted);
    ASSERT_TRUE(r.navigating);
    EXPECT_EQ(r.first_sigma_aligning_deg, 180.0);  // the old heading is not kept as known
    // A new levelling window from the command, then the budget from it.
    EXPECT_NEAR(r.aligned_at_s, restart_s + s.gyrocompass_budget_s, 0.05);
    EXPECT_TRUE(r.heading_known);
    EXPECT_LT(std::abs(r.heading_error_deg), 3.0 * r.heading_sigma_deg);
    EXPECT_LT(std::abs(r.heading_error_deg), 5.0);  // and north, not the 40 deg given
  }
  // A configuration that cannot gyrocompass says so, and nothing changes.
  NavigatorSettings s = gyrocompass_settings(FilterKind::kEkf);
  s.heading_source = InitialHeading::kGiven;
  s.level_whole_cycles = false;
  Navigator nav(s);
  EXPECT_NE(nav.start_gyrocompass(), nullptr);
  EXPECT_EQ(gyrocompass_start_refusal(s), nav.start_gyrocompass());
}

TEST(NavigatorGyrocompass, ATargetSigmaEndsAlignmentEarlyAtACycleEnd) {
  NavigatorSettings s = gyrocompass_settings(FilterKind::kEkf);
  s.gyrocompass_budget_s = 20 * kScheme.cycle_s();
  const double noise = 1e-5;
  // Reached after about 4 cycles: the limit at 64 s.
  s.gyrocompass_target_sigma_deg = gyrocompass_limit_deg(noise, 30.0, 4 * kScheme.cycle_s()) * 1.05;
  const Result r = run(s, Vec3::Zero(), noise, 8 * kScheme.cycle_s());
  ASSERT_TRUE(r.navigating);
  const double cycles = r.aligned_at_s / kScheme.cycle_s();
  EXPECT_NEAR(cycles, std::round(cycles), 0.01);  // at a cycle end
  EXPECT_GE(cycles, 3.0);
  EXPECT_LE(cycles, 6.0);
  EXPECT_LE(r.heading_sigma_deg, s.gyrocompass_target_sigma_deg * 1.01);
}

TEST(NavigatorGyrocompass, RefusesNearThePoleAndWithoutABudgetSayingWhy) {
  NavigatorSettings s = gyrocompass_settings(FilterKind::kPaper);
  s.ahrs.strapdown.latitude_deg = 85.0;
  ASSERT_NE(navigator_settings_refusal(s), nullptr);
  try {
    Navigator nav(s);
    ADD_FAILURE() << "latitude 85 deg accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("latitude"), std::string::npos) << e.what();
  }
  s.ahrs.strapdown.latitude_deg = 30.0;
  s.gyrocompass_budget_s = 0.0;
  try {
    Navigator nav(s);
    ADD_FAILURE() << "a budget of 0 s accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("budget"), std::string::npos) << e.what();
  }
  // A given heading needs neither.
  s.heading_source = InitialHeading::kGiven;
  s.ahrs.strapdown.latitude_deg = 85.0;
  EXPECT_EQ(navigator_settings_refusal(s), nullptr);
}

// The daemon's encoder samples come from the motor thread, late by its
// wake-up (tens of us, milliseconds under load) and now and then missing.
// Between two of them a straight line misses the table's acceleration
// (up to 0.01 deg mid-turn at 200 Hz with 0.5 s steps), and the
// gyrocompass, started mid-turn by the command, took that jitter at its
// cycles' ends for Earth rate: from an error-free gyro, north 0.1-4.6 deg
// off at a 1-sigma of 0.17-82 deg (printed below). Along the commanded profile
// (TableStatus::commanded) the angles are exact wherever the table follows it.
struct LateEncoders {
  double restart_s = 10.0;    // the command, while navigating
  double late_max_s = 0.005;  // each encoder sample late by up to this (uniform), s
  double missing = 0.01;      // the chance that a motor tick starts a hole of 1-8 samples, -
  bool told_profile = true;   // the navigator is told the commanded segment each pass
};
struct North {
  bool found = false;
  double error_deg = 0.0, sigma_deg = 180.0;
};

North north_with_late_encoders(const LateEncoders& c) {
  const motor::RotaryScheme scheme = motor::RotaryScheme::paper16(0.5);  // the daemon test's 8 s cycle
  constexpr double kRate = 200.0;
  NavigatorSettings s;
  s.imu_rate_hz = kRate;
  s.filter = FilterKind::kEkf;
  s.initial_attitude = InitialAttitude::kLevel;
  s.level_window_s = scheme.cycle_s();
  s.heading_known = true;
  s.heading_deg = kTruth.heading_deg + 20.0;
  s.gyrocompass_budget_s = 2 * scheme.cycle_s();
  s.gyro_noise_rad_s_rthz = 1e-7;
  s.ahrs.strapdown.latitude_deg = 30.0;
  s.table_accel_max_rad_s2 = scheme.accel_max_rad_s2();
  s.table_tracking_deg = c.told_profile ? 0.0 : -1.0;
  sensors::VehicleMotionSettings at_rest;
  at_rest.initial = kTruth;
  const motor::Sequencer seq(scheme);
  const sensors::SimRig rig(sensors::RigSettings{}, sensors::VehicleMotion(at_rest), sensors::table_following(seq));
  Navigator nav(s);
  const double dt = 1.0 / kRate;
  auto ns = [](double t) { return kT0Ns + std::llround(t * 1e9); };
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  nav.add_encoder({ns(0.0), rig.at(0.0).table.angles});
  bool restarted = false;
  int hole_left = 0;
  for (long k = 1; static_cast<double>(k) * dt <= c.restart_s + 3.0 * scheme.cycle_s(); ++k) {
    const double t = static_cast<double>(k) * dt;
    if (!restarted && t >= c.restart_s) {
      EXPECT_EQ(nav.start_gyrocompass(), nullptr);
      restarted = true;
    }
    if (hole_left == 0 && uniform() < c.missing) hole_left = 1 + static_cast<int>(uniform() * 8.0);
    if (hole_left > 0) {
      --hole_left;
    } else {
      // Stamped when read, the angle read then: the stamp rounded to a nanosecond.
      const std::int64_t t_enc_ns = ns(t + c.late_max_s * uniform());
      nav.add_encoder({t_enc_ns, rig.at(static_cast<double>(t_enc_ns - kT0Ns) * 1e-9).table.angles});
    }
    nav.set_table_status({true, static_cast<std::uint32_t>(t / scheme.cycle_s()), seq.segment(t, kT0Ns)});
    const sensors::IdealImu ideal = rig.ideal_imu(t - dt, t);
    nav.add_imu({ns(t), ideal.gyro_rad_s, ideal.accel_m_s2});
    for (NavOutput out; nav.next(out);) {
      const bool after_command = static_cast<double>(out.t_ns - kT0Ns) * 1e-9 > c.restart_s + 1.0;
      if (out.state != NavState::kNavigating || !after_command) continue;
      return {true, wrap_deg_180(out.heading_deg - kTruth.heading_deg), out.sigma_deg[2]};
    }
  }
  return {};
}

TEST(NavigatorGyrocompass, StartedMidTurnWithLateEncoderSamplesItFindsNorthAlongTheCommandedProfile) {
  // At a step's start, a quarter and a half into it, and late in it.
  for (const double restart_s : {10.0, 10.1, 10.25, 10.37}) {
    SCOPED_TRACE(restart_s);
    LateEncoders c;
    c.restart_s = restart_s;
    const North along = north_with_late_encoders(c);
    c.told_profile = false;
    const North line = north_with_late_encoders(c);
    ASSERT_TRUE(along.found);
    EXPECT_LE(std::abs(along.error_deg), 3.0 * along.sigma_deg);
    // The gyro's own angle random walk (1e-7 rad/s/sqrt(Hz)) over 16 s: 0.002 deg.
    EXPECT_LT(std::abs(along.error_deg), 0.01);
    EXPECT_LT(along.sigma_deg, 0.01);
    std::printf("command at %.2f s: north %.4f deg off at a 1-sigma of %.4f; along the encoders' line %.4f at %.4f\n",
                restart_s, along.error_deg, along.sigma_deg, line.error_deg, line.sigma_deg);
  }
}
