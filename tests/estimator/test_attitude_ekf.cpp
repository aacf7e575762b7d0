// The Kalman filter (estimator/attitude_ekf.hpp) inside the navigator,
// against the simulator's truth: tilt converges from a wrong start, the bias
// states converge with rotation and stay unobservable without it, the
// covariance stays symmetric positive definite, the gates refuse what is not
// gravity, the angle sigmas match a numerical Jacobian, and the table is a
// rate reference for the gyro's scale factor about the vertical while the
// vehicle rests, and no reference while it creeps.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>

#include <Eigen/Eigenvalues>

#include "estimator/attitude_ekf.hpp"
#include "estimator/navigator.hpp"
#include "sensors/error_model.hpp"
#include "sensors/sim_rig.hpp"

using namespace rotahrs;

namespace {

constexpr double kRateHz = 100.0;
constexpr std::int64_t kT0Ns = 1'000'000'000;
const Attitude kTruth{3.0, -2.0, 40.0};

struct SimRun {
  bool rotating = true;
  motor::Sequencer seq{motor::RotaryScheme::paper16(1.0)};  // 16 s cycle
  sensors::TriadErrorSettings gyro, accel;
  // May change the accelerometer sample at time t (a disturbance).
  std::function<void(double t_s, Vec3& accel)> disturb = [](double, Vec3&) {};
  // Encoder samples reach the navigator this much after the IMU sample of
  // the same time (a motor thread running late), s.
  double encoder_lag_s = 0.0;
  sensors::VehicleMotionSettings motion = [] {
    sensors::VehicleMotionSettings m;
    m.initial = kTruth;
    return m;
  }();

  sensors::SimRig rig() const {
    return sensors::SimRig(sensors::RigSettings{}, sensors::VehicleMotion(motion),
                           rotating ? sensors::table_following(seq) : sensors::table_held_at_zero());
  }

  // Feeds [0, duration_s]; on_record(out, truth) for every record.
  void feed(Navigator& nav, double duration_s, const std::function<void(const NavOutput&, const Attitude&)>& on) {
    const sensors::SimRig r = rig();
    sensors::TriadErrorModel g(gyro, 11), a(accel, 12);
    const double dt = 1.0 / kRateHz;
    auto ns = [](double t) { return kT0Ns + std::llround(t * 1e9); };
    nav.set_table_status({rotating, 0, {}});
    nav.add_encoder({ns(0.0), r.at(0.0).table.angles});
    double encoders_until_s = 0.0;
    for (long k = 1; static_cast<double>(k) * dt <= duration_s; ++k) {
      const double t = static_cast<double>(k) * dt;
      for (; encoders_until_s + dt <= t - encoder_lag_s + 1e-9; encoders_until_s += dt)
        nav.add_encoder({ns(encoders_until_s + dt), r.at(encoders_until_s + dt).table.angles});
      const sensors::IdealImu ideal = r.ideal_imu(t - dt, t);
      Vec3 f = a.apply(ideal.accel_m_s2, dt);
      disturb(t, f);
      nav.add_imu({ns(t), g.apply(ideal.gyro_rad_s, dt), f});
      for (NavOutput out; nav.next(out);)
        on(out, attitude_from_dcm(r.at(static_cast<double>(out.t_ns - kT0Ns) * 1e-9).C_d_n));
    }
  }
};

NavigatorSettings ekf_settings() {
  NavigatorSettings s;
  s.imu_rate_hz = kRateHz;
  s.filter = FilterKind::kEkf;
  s.initial_attitude = InitialAttitude::kGiven;
  s.given_attitude = kTruth;
  s.gyro_noise_rad_s_rthz = 0.009 * kDegToRad;
  s.accel_noise_m_s2_rthz = 100e-6 * 9.80665;
  s.output_decimation = 10;
  return s;
}

double tilt_error_deg(const NavOutput& o, const Attitude& t) {
  return std::max(std::abs(o.pitch_deg - t.pitch_deg), std::abs(o.roll_deg - t.roll_deg));
}

}  // namespace

TEST(AttitudeEkf, TiltConvergesFromATwoDegreeErrorWithinAMinute) {
  SimRun run;
  run.accel.noise_density = 100e-6 * 9.80665;
  run.gyro.noise_density = 0.009 * kDegToRad;
  NavigatorSettings s = ekf_settings();
  s.given_attitude.pitch_deg += 2.0;
  s.given_attitude.roll_deg -= 2.0;
  s.ekf.given_sigma_deg = 3.0;
  Navigator nav(s);
  double worst_after_60 = 0.0, worst_ratio_after_60 = 0.0;
  run.feed(nav, 120.0, [&](const NavOutput& o, const Attitude& t) {
    const double e = tilt_error_deg(o, t);
    if (static_cast<double>(o.t_ns - kT0Ns) * 1e-9 >= 60.0) {
      worst_after_60 = std::max(worst_after_60, e);
      worst_ratio_after_60 = std::max(worst_ratio_after_60, e / std::min(o.sigma_deg[0], o.sigma_deg[1]));
    }
  });
  EXPECT_LT(worst_after_60, 0.05);
  EXPECT_LT(worst_ratio_after_60, 3.0);  // and it says how well it knows
}

TEST(AttitudeEkf, GyroBiasConvergesWithRotationAndIsUnobservableAboutTheVerticalWithout) {
  const Vec3 bias_rad_s = Vec3(10.0, -15.0, 20.0) * kDegPerHourToRadPerSec;
  for (const bool rotating : {true, false}) {
    SCOPED_TRACE(rotating ? "rotating" : "fixed");
    SimRun run;
    run.rotating = rotating;
    run.gyro.bias = bias_rad_s;
    run.accel.noise_density = 100e-6 * 9.80665;
    NavigatorSettings s = ekf_settings();
    s.gyro_bias_rad_s = 30.0 * kDegPerHourToRadPerSec;
    s.ekf.gyro_bias_drift_rad_s = 1.0 * kDegPerHourToRadPerSec;
    Navigator nav(s);
    NavOutput last;
    run.feed(nav, 900.0, [&](const NavOutput& o, const Attitude&) { last = o; });
    const AttitudeEkf& ekf = nav.ekf();
    const Eigen::Matrix<double, 3, 3> P_bg = ekf.covariance().block<3, 3>(3, 3);
    for (int i = 0; i < 3; ++i) {
      const double err = ekf.gyro_bias_rad_s()[i] - bias_rad_s[i];
      const double sigma = std::sqrt(P_bg(i, i));
      EXPECT_LE(std::abs(err), 3.0 * sigma) << "axis " << i;
      if (rotating) {
        EXPECT_LT(sigma, 0.5 * s.gyro_bias_rad_s) << "axis " << i;  // learnt
      }
    }
    if (!rotating) {
      // Table at zero, vehicle static: b's z axis is near the vertical, about
      // which gravity tells nothing. That bias stays near its prior while the
      // horizontal ones are learnt from the tilt they cause.
      EXPECT_GT(std::sqrt(P_bg(2, 2)), 0.5 * s.gyro_bias_rad_s);
      EXPECT_LT(std::sqrt(P_bg(0, 0)), 0.2 * s.gyro_bias_rad_s);
      EXPECT_LT(std::sqrt(P_bg(1, 1)), 0.2 * s.gyro_bias_rad_s);
    }
  }
}

TEST(AttitudeEkf, CovarianceStaysSymmetricPositiveDefiniteOverALongRun) {
  SimRun run;
  run.gyro.bias = Vec3::Constant(15.0 * kDegPerHourToRadPerSec);
  run.gyro.dK << 2e-3, -0.0105, -0.0105, -0.0105, 2e-3, -0.0105, -0.0105, 0.0105, 2e-3;
  run.gyro.noise_density = 0.009 * kDegToRad;
  run.accel.bias = Vec3::Constant(0.049);
  run.accel.noise_density = 100e-6 * 9.80665;
  NavigatorSettings s = ekf_settings();
  s.ekf.scale_factor_sigma = 2e-3;
  s.ekf.misalignment_sigma_rad = 0.0105;
  Navigator nav(s);
  double worst_asym = 0.0, min_eig = 1.0;
  long checked = 0;
  run.feed(nav, 1800.0, [&](const NavOutput&, const Attitude&) {
    const AttitudeEkf::MatN& P = nav.ekf().covariance();
    worst_asym = std::max(worst_asym, (P - P.transpose()).cwiseAbs().maxCoeff());
    if (++checked % 100 == 0)
      min_eig = std::min(min_eig, Eigen::SelfAdjointEigenSolver<AttitudeEkf::MatN>(P).eigenvalues().minCoeff());
  });
  EXPECT_EQ(worst_asym, 0.0);
  EXPECT_GT(min_eig, 0.0);
  EXPECT_EQ(nav.counters().filter_resets, 0u);
}

TEST(AttitudeEkf, GatesRefuseWhatIsNotGravity) {
  SimRun run;
  run.accel.noise_density = 100e-6 * 9.80665;
  // 30 s: a 0.2 s surge of +1 g along b's y axis (|f| - g far beyond the
  // gate); 60 s: a 0.3 s sideways push of 0.4 m/s^2, whose |f| hardly
  // changes but whose direction does.
  run.disturb = [](double t, Vec3& f) {
    if (t > 30.0 && t <= 30.2) f.y() += 9.80665;
    if (t > 60.0 && t <= 60.3) f.x() += 0.4;
  };
  Navigator nav(ekf_settings());
  double worst = 0.0, worst_ratio = 0.0;
  NavOutput last;
  bool saw_flag = false;
  run.feed(nav, 90.0, [&](const NavOutput& o, const Attitude& t) {
    worst = std::max(worst, tilt_error_deg(o, t));
    worst_ratio = std::max(worst_ratio, tilt_error_deg(o, t) / std::min(o.sigma_deg[0], o.sigma_deg[1]));
    saw_flag = saw_flag || o.flags.gravity_rejected;
    last = o;
  });
  EXPECT_GE(last.counters.gravity_rejected_norm, 2u);
  EXPECT_GE(last.counters.gravity_rejected_chi2, 1u);
  EXPECT_TRUE(saw_flag);
  EXPECT_GT(last.counters.gravity_updates, 800u);
  // 0.4 m/s^2 taken as gravity would tilt by 2.3 deg; what the windows
  // after the refused one let through stays inside the reported 3 sigma.
  EXPECT_LT(worst, 0.1);
  EXPECT_LT(worst_ratio, 3.0);
}

TEST(AttitudeEkf, AngleSigmasMatchANumericalJacobian) {
  EkfSettings settings;
  EkfSensorSpec spec;
  AttitudeEkf ekf(settings, spec);
  ekf.start(0.3 * kDegToRad, 2.0 * kDegToRad);
  ekf.inflate_attitude(0.1 * kDegToRad);
  const Mat3 P = ekf.covariance().block<3, 3>(0, 0);
  for (const Attitude& a : {Attitude{30.0, 20.0, 70.0}, Attitude{-60.0, 100.0, 300.0}, Attitude{0.0, 0.0, 0.0}}) {
    const Mat3 C = dcm_from_attitude(a);
    // d(pitch, roll, heading) / d(phi) by central differences of C <- Exp(phi) C.
    Mat3 J;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d[k] = h;
      const Attitude p = attitude_from_dcm(quat_from_rotation_vector(d).toRotationMatrix() * C);
      const Attitude m = attitude_from_dcm(quat_from_rotation_vector(-d).toRotationMatrix() * C);
      J(0, k) = (p.pitch_deg - m.pitch_deg) * kDegToRad / (2 * h);
      J(1, k) = (p.roll_deg - m.roll_deg) * kDegToRad / (2 * h);
      J(2, k) = wrap_deg_180(p.heading_deg - m.heading_deg) * kDegToRad / (2 * h);
    }
    const Mat3 P_euler = J * P * J.transpose();
    const Vec3 sigma = ekf.euler_sigma_rad(C);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(sigma[i], std::sqrt(P_euler(i, i)), 1e-6 * sigma[i]) << i;
  }
}

namespace {

// The paper's scheme (8 s raised-cosine steps: slower than 0.5 deg/s for
// 0.54 s at each step's end), the paper's constant gyro errors.
SimRun paper_scheme_run() {
  SimRun run;
  run.seq = motor::Sequencer{motor::RotaryScheme::paper16(8.0)};
  run.gyro.bias = Vec3::Constant(15.0 * kDegPerHourToRadPerSec);
  run.gyro.dK << 2e-3, -0.0105, -0.0105, -0.0105, 2e-3, -0.0105, -0.0105, 0.0105, 2e-3;
  run.gyro.noise_density = 0.009 * kDegToRad;
  run.accel.noise_density = 100e-6 * 9.80665;
  return run;
}

struct HeadingFigures {
  double peak_after_cycle_deg = 0.0;  // |heading error| after the first 128 s cycle
  double worst_ratio = 0.0;           // |error| / sigma, any angle, any record
  NavOutput last;
};

HeadingFigures run_heading(SimRun& run, Navigator& nav, double duration_s) {
  HeadingFigures f;
  run.feed(nav, duration_s, [&](const NavOutput& o, const Attitude& t) {
    const double t_s = static_cast<double>(o.t_ns - kT0Ns) * 1e-9;
    const double e_h = std::abs(std::remainder(o.heading_deg - t.heading_deg, 360.0));
    if (t_s > 128.0) f.peak_after_cycle_deg = std::max(f.peak_after_cycle_deg, e_h);
    const double errs[] = {std::abs(o.pitch_deg - t.pitch_deg), std::abs(o.roll_deg - t.roll_deg), e_h};
    for (int i = 0; i < 3; ++i) f.worst_ratio = std::max(f.worst_ratio, errs[i] / o.sigma_deg[i]);
    f.last = o;
  });
  return f;
}

}  // namespace

TEST(AttitudeEkf, TheTableIsARateReferenceForTheScaleFactorAboutTheVertical) {
  // Gravity cannot see the z gyro's scale factor while the outer gimbal
  // turns b's z about the vertical; the turn between two rests can.
  SimRun run = paper_scheme_run();
  run.gyro.noise_density = 0.0;  // else the heading's random walk hides the scale factor's part
  NavigatorSettings s = ekf_settings();
  Navigator with(s);
  const HeadingFigures on = run_heading(run, with, 640.0);
  s.ekf.rate_ref_min_dwell_s = 0.0;
  Navigator without(s);
  const HeadingFigures off = run_heading(run, without, 640.0);

  // Two references per 8 s step (one each end); most of them taken.
  EXPECT_GT(on.last.counters.rate_ref_updates, 60u);
  EXPECT_EQ(off.last.counters.rate_ref_updates, 0u);
  const double K_zz_sigma_on = std::sqrt(with.ekf().covariance()(9 + 8, 9 + 8));
  const double K_zz_sigma_off = std::sqrt(without.ekf().covariance()(9 + 8, 9 + 8));
  EXPECT_LT(K_zz_sigma_on, 0.05 * s.ekf.scale_factor_sigma);
  EXPECT_GT(K_zz_sigma_off, 4.0 * K_zz_sigma_on);
  // Against the simulator's truth: the estimate, within 3 sigma.
  EXPECT_LE(std::abs(with.ekf().scale_misalignment()(2, 2) - run.gyro.dK(2, 2)), 3.0 * K_zz_sigma_on);
  // The heading the half turns of the outer gimbal take off (0.077 deg
  // here), three times smaller with the rate reference (0.019).
  EXPECT_GT(off.peak_after_cycle_deg, 0.05);
  EXPECT_LT(on.peak_after_cycle_deg, off.peak_after_cycle_deg / 3.0);
  EXPECT_LT(on.worst_ratio, 3.0);
  EXPECT_LT(off.worst_ratio, 3.0);
}

TEST(AttitudeEkf, ACreepingVehicleIsNoRateReference) {
  // A heading swing of +-3 deg over 200 s: at most 0.09 deg/s, slower than
  // any gravity test could see, and as large over a step as the scale
  // factor's effect. Where the rest test lets a turn through, the chi-square
  // test or the creep's sigma must keep the output honest.
  SimRun run = paper_scheme_run();
  run.motion.kind = sensors::VehicleMotionSettings::Kind::kSwing;
  run.motion.swing_amplitude_deg = 3.0;
  run.motion.swing_frequency_hz = 0.005;
  Navigator nav(ekf_settings());
  const HeadingFigures f = run_heading(run, nav, 640.0);
  EXPECT_LT(f.worst_ratio, 3.0);
  // Rests are rare: the creep is slower than the gate only near the swing's ends.
  EXPECT_LT(f.last.counters.rate_ref_updates, 40u);
  const AttitudeEkf::MatN& P = nav.ekf().covariance();
  for (int k = 0; k < 9; ++k)
    EXPECT_LE(std::abs(nav.ekf().scale_misalignment()(k / 3, k % 3) - run.gyro.dK(k / 3, k % 3)),
              3.0 * std::sqrt(P(9 + k, 9 + k)))
        << "K entry " << k;
}

TEST(AttitudeEkf, AnExtrapolatedTableAngleWidensTheOneSigma) {
  // The motor thread 50 ms late (beyond max_encoder_wait_s, 20 ms) while the
  // table turns at up to 360 deg/s: the navigator goes on with table angles
  // extrapolated from the last encoder pair, 40 ms beyond it, and every such
  // record must say how far off that may be.
  for (const FilterKind filter : {FilterKind::kEkf, FilterKind::kPaper}) {
    SCOPED_TRACE(to_string(filter));
    SimRun run;
    run.encoder_lag_s = 0.05;
    NavigatorSettings s = ekf_settings();
    s.filter = filter;
    s.output_decimation = 1;
    Navigator nav(s);
    double worst_ratio = 0.0, worst_error_deg = 0.0;
    std::uint64_t extrapolated = 0;
    run.feed(nav, 40.0, [&](const NavOutput& o, const Attitude& t) {
      if (o.state != NavState::kNavigating) return;
      extrapolated += o.flags.encoder_extrapolated ? 1 : 0;
      const double e[3] = {o.pitch_deg - t.pitch_deg, o.roll_deg - t.roll_deg,
                           std::remainder(o.heading_deg - t.heading_deg, 360.0)};
      for (int i = 0; i < 3; ++i) {
        worst_error_deg = std::max(worst_error_deg, std::abs(e[i]));
        worst_ratio = std::max(worst_ratio, std::abs(e[i]) / o.sigma_deg[i]);
      }
    });
    EXPECT_GT(extrapolated, 1000u);
    EXPECT_GT(worst_error_deg, 0.1) << "the extrapolation is off by tenths of a degree mid-turn";
    EXPECT_LT(worst_ratio, 3.0);
  }
}

TEST(AttitudeEkf, LevellingOverACycleHandsTheFilterTheAccelerometerBias) {
  // Levelled over one whole cycle, the tilt is free of the bias, and the
  // window has measured the bias too. A filter that started from zero bias
  // pulled the tilt by the bias's share in the first turns: 0.3 deg at
  // 5 mg in the daemon under load (docs/estimator.md sec. 4.5).
  SimRun run;
  run.accel.bias = Vec3(5e-3, -4e-3, 3e-3) * 9.80665;
  run.accel.noise_density = 100e-6 * 9.80665;
  run.gyro.noise_density = 0.009 * kDegToRad;
  NavigatorSettings s = ekf_settings();
  s.initial_attitude = InitialAttitude::kLevel;
  s.level_window_s = 16.0;  // one cycle of paper16(1.0)
  s.heading_deg = kTruth.heading_deg;
  s.output_decimation = 1;
  Navigator nav(s);
  bool first = true;
  double worst_tilt_deg = 0.0, worst_ratio = 0.0;
  run.feed(nav, 48.0, [&](const NavOutput& o, const Attitude& t) {
    if (o.state != NavState::kNavigating) return;
    if (first) {
      first = false;
      for (int i = 0; i < 3; ++i)
        EXPECT_NEAR(o.accel_bias_b_m_s2[i], run.accel.bias[i], 0.3e-3 * 9.80665) << "axis " << i;
    }
    worst_tilt_deg = std::max(worst_tilt_deg, tilt_error_deg(o, t));
    worst_ratio = std::max(worst_ratio, tilt_error_deg(o, t) / std::min(o.sigma_deg[0], o.sigma_deg[1]));
  });
  EXPECT_FALSE(first) << "navigation started";
  // From zero bias the peak was 0.28 deg; what is left is the gyro noise's
  // (0.009 deg/s/sqrt(Hz) through 360 deg/s turns).
  EXPECT_LT(worst_tilt_deg, 0.12);
  EXPECT_LT(worst_ratio, 3.0);
  std::cout << "[ ekf ] levelled start, 5 mg bias: peak tilt error " << worst_tilt_deg << " deg over two cycles\n";
}

TEST(AttitudeEkf, TheForwardSpeedStateKeepsATurnsCentripetalAccelerationOutOfTheTilt) {
  // An AUV at 2 m/s turns 90 deg in 20 s and back (9 deg/s at the peak):
  // 0.31 m/s^2 towards the turn's centre for 20 s, 1.8 deg of apparent
  // roll. Measurement noise white in time averages away over the turn's
  // 200 windows; the speed as a state does not (docs/estimator.md sec. 4.2).
  // Without it (turn_speed_m_s = 0) the worst error was 4.6 sigma, with it
  // 2.6.
  SimRun run;
  run.accel.noise_density = 100e-6 * 9.80665;
  run.gyro.noise_density = 0.009 * kDegToRad;
  run.seq = motor::Sequencer{motor::RotaryScheme::paper16(8.0)};  // the paper's steps
  run.motion.kind = sensors::VehicleMotionSettings::Kind::kScript;
  const Attitude after_turn{kTruth.pitch_deg, kTruth.roll_deg, kTruth.heading_deg + 90.0};
  run.motion.waypoints = {{0.0, kTruth}, {40.0, kTruth}, {60.0, after_turn}, {100.0, after_turn}, {120.0, kTruth}};
  run.motion.velocity_waypoints = {{0.0, Vec3(0, 2.0, 0)}, {140.0, Vec3(0, 2.0, 0)}};
  auto run_with = [&](double turn_speed_m_s, double& speed_m_s, double& speed_sigma_m_s) {
    NavigatorSettings s = ekf_settings();
    s.ekf.turn_speed_m_s = turn_speed_m_s;
    s.output_decimation = 1;
    Navigator nav(s);
    double worst_ratio = 0.0;
    run.feed(nav, 140.0, [&](const NavOutput& o, const Attitude& t) {
      worst_ratio = std::max(worst_ratio, tilt_error_deg(o, t) / std::min(o.sigma_deg[0], o.sigma_deg[1]));
      if (o.t_ns - kT0Ns == 60'000'000'000) {  // the first turn's end
        speed_m_s = nav.ekf().forward_speed_m_s();
        speed_sigma_m_s = std::sqrt(nav.ekf().covariance()(24, 24));
      }
    });
    return worst_ratio;
  };
  double speed = 0.0, speed_sigma = 0.0;
  const double with_state = run_with(1.5, speed, speed_sigma);
  EXPECT_LT(with_state, 3.0);
  // Learnt in the first turn, against the simulator's 2 m/s.
  EXPECT_LE(std::abs(speed - 2.0), 3.0 * speed_sigma) << speed << " +- " << speed_sigma;
  EXPECT_LT(speed_sigma, 0.3);
  double unused = 0.0;
  const double without = run_with(0.0, unused, unused);
  EXPECT_GT(without, 3.0) << "without the state the turn puts the tilt beyond 3 sigma";
  std::cout << "[ ekf ] 2 m/s turn: worst |tilt error| / sigma " << with_state << " with the speed state (" << speed
            << " +- " << speed_sigma << " m/s learnt), " << without << " without\n";
}
