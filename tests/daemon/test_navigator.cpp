// The navigator against the simulator's truth: an ideal IMU and exact
// encoders on a rotating table give the vehicle attitude to encoder-timing
// accuracy; bad samples, gaps and clock jumps are counted and survived.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "estimator/navigator.hpp"
#include "sensors/sim_rig.hpp"

using namespace rotahrs;

namespace {

constexpr double kImuRateHz = 200.0;
constexpr double kEncoderRateHz = 500.0;
constexpr std::int64_t kT0Ns = 1'000'000'000;  // monotonic clocks do not start at zero

const Attitude kTruth{2.0, -1.0, 30.0};

struct Feed {
  motor::Sequencer seq{motor::RotaryScheme::paper16(1.0)};  // 16 s cycle keeps the test short
  sensors::SimRig rig;
  double encoder_late_s = 0.0;  // encoder stamps are this late
  // Return false to drop the sample; may modify it.
  std::function<bool(ImuSample&)> imu_hook = [](ImuSample&) { return true; };
  Feed()
      : rig(sensors::RigSettings{}, sensors::VehicleMotion([] {
              sensors::VehicleMotionSettings m;
              m.initial = kTruth;
              return m;
            }()),
            sensors::table_following(seq)) {}

  static std::int64_t ns(double t_s) { return kT0Ns + std::llround(t_s * 1e9); }

  // Runs [0, duration_s] through nav in time order; returns the worst
  // attitude error (deg) over records after check_from_s.
  double run(Navigator& nav, double duration_s, double check_from_s, NavOutput& last) {
    const double dt = 1.0 / kImuRateHz, de = 1.0 / kEncoderRateHz;
    double worst = 0.0;
    long k = 1, e = 0;
    while (static_cast<double>(k) * dt <= duration_s) {
      const double t_imu = static_cast<double>(k) * dt, t_enc = static_cast<double>(e) * de;
      if (t_enc <= t_imu) {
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

// A frozen process (SIGSTOP, a debugger, a VM pause) as the daemon's threads
// deliver it afterwards: the motor loop skips the periods it missed (no
// encoder samples inside the freeze), the IMU source catches up with its
// old stamps until the IMU ring (256 samples) is full, losing the rest, and
// the estimator then gets the newest encoder sample before the late burst.
struct FreezeCheck {
  std::uint64_t records = 0, judged = 0, violations = 0, realignments = 0;
  double worst_ratio = 0.0;        // max |error| / (3 sigma) over records marked valid
  double final_error_deg = 180.0;  // worst angle of the last record
  NavState final_state = NavState::kWaiting;
};

FreezeCheck run_freeze(double freeze_at_s, double freeze_s, double duration_s) {
  Feed f;
  Navigator nav(settings_for(f));
  const double dt = 1.0 / kImuRateHz, de = 1.0 / kEncoderRateHz;
  const double thaw_s = freeze_at_s + freeze_s, ring_s = 256 * dt;
  FreezeCheck c;
  auto drain = [&] {
    for (NavOutput out; nav.next(out);) {
      ++c.records;
      const double t_s = static_cast<double>(out.t_ns - kT0Ns) * 1e-9;
      const Attitude truth = attitude_from_dcm(f.rig.at(t_s).C_d_n);
      const double e[3] = {out.pitch_deg - truth.pitch_deg, out.roll_deg - truth.roll_deg,
                           wrap_deg_180(out.heading_deg - truth.heading_deg)};
      c.final_error_deg = std::max({std::abs(e[0]), std::abs(e[1]), std::abs(e[2])});
      c.final_state = out.state;
      if (out.state != NavState::kNavigating) continue;  // not marked valid
      ++c.judged;
      bool bad = false;
      for (int a = 0; a < 3; ++a) {
        const double ratio = std::abs(e[a]) / (3.0 * out.sigma_deg[static_cast<std::size_t>(a)]);
        c.worst_ratio = std::max(c.worst_ratio, ratio);
        bad = bad || ratio > 1.0;
      }
      if (bad) ++c.violations;
    }
  };
  auto imu = [&](double t) {
    const sensors::IdealImu ideal = f.rig.ideal_imu(t - dt, t);
    nav.add_imu({Feed::ns(t), ideal.gyro_rad_s, ideal.accel_m_s2});
  };
  long k = 1, e = 0;
  bool thawed = freeze_s <= 0.0;
  while (static_cast<double>(k) * dt <= duration_s) {
    const double t_imu = static_cast<double>(k) * dt, t_enc = static_cast<double>(e) * de;
    const bool frozen = !thawed && t_imu > freeze_at_s && t_imu <= thaw_s;
    if (frozen) {
      // What the threads did meanwhile, delivered at the thaw.
      while (static_cast<double>(e) * de <= thaw_s) ++e;  // motor: periods skipped
      const double t_last_enc = static_cast<double>(e - 1) * de;
      nav.add_encoder({Feed::ns(t_last_enc), f.rig.at(t_last_enc).table.angles});
      for (; static_cast<double>(k) * dt <= thaw_s; ++k)
        if (static_cast<double>(k) * dt <= freeze_at_s + ring_s) imu(static_cast<double>(k) * dt);  // ring full: lost
      thawed = true;
      drain();
      continue;
    }
    if (t_enc <= t_imu) {
      nav.add_encoder({Feed::ns(t_enc), f.rig.at(t_enc).table.angles});
      ++e;
    } else {
      imu(t_imu);
      ++k;
    }
    drain();
  }
  c.realignments = nav.counters().realignments;
  return c;
}

}  // namespace

TEST(Navigator, AFrozenProcessNeverGivesAWrongAttitudeMarkedValid) {
  // Feed's 16 s cycle: a freeze mid-step, navigating since the first cycle.
  for (const double freeze_s : {0.0, 0.5, 1.0, 3.0, 10.0, 30.0}) {
    SCOPED_TRACE(freeze_s);
    const FreezeCheck c = run_freeze(16.0 + 3.3, freeze_s, 16.0 + 3.3 + freeze_s + 2 * 16.0 + 1.0);
    std::cout << "[ freeze ] " << freeze_s << " s: " << c.judged << " of " << c.records
              << " records marked valid, worst |error| / 3 sigma " << c.worst_ratio << ", realignments "
              << c.realignments << ", final error " << c.final_error_deg << " deg\n";
    EXPECT_GT(c.judged, 0u);
    EXPECT_EQ(c.violations, 0u) << "worst |error| / 3 sigma " << c.worst_ratio;
    // Back to navigating (levelled again where it had to), and right: the
    // heading kept is the last one measured with the table known.
    EXPECT_EQ(c.final_state, NavState::kNavigating);
    EXPECT_LT(c.final_error_deg, 0.02);
    // Longer than the IMU ring holds, the gap cannot be carried across.
    EXPECT_EQ(c.realignments, freeze_s > 256.0 / kImuRateHz ? 1u : 0u);
  }
}
