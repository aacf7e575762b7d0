// Gyrocompassing (estimator/gyrocompass.hpp) against closed forms: gyro
// samples are the exact rotation increments of an IMU on a table (the
// paper's scheme) on a vehicle at rest on the rotating Earth, built from the
// kinematics C_b_i(t) = exp([w_ie_n] t) C_d_n C_b_d(t); the heading must come
// back exactly, a constant bias must not move it, and white noise must give
// the angle random walk limit N / (Omega cos(lat) sqrt(T)).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <iostream>
#include <random>
#include <vector>

#include "estimator/ahrs.hpp"
#include "estimator/gyrocompass.hpp"
#include "motor/scheme.hpp"

using namespace rotahrs;

namespace {

Mat3 exp_so3(const Vec3& phi) { return quat_from_rotation_vector(phi).toRotationMatrix(); }

Vec3 log_so3(const Mat3& C) {
  const Eigen::AngleAxisd aa(C);
  return aa.axis() * aa.angle();
}

struct Rig {
  Attitude vehicle{2.0, -3.0, 137.0};
  double latitude_deg = 30.0;
  double rate_hz = 50.0;
  Mat3 C_b_r = dcm_from_euler({0.3 * kDegToRad, -0.2 * kDegToRad, 0.5 * kDegToRad});
  motor::Sequencer seq{motor::RotaryScheme::paper16(2.0)};  // 32 s cycle
  bool table_held = false;                                  // the table stopped where it starts
  double yaw_rate_deg_s = 0.0;                              // the vehicle's heading drifts (not at rest)
  TableAngles table(double t_s) const { return seq.at(table_held ? 0.0 : t_s).angles; }

  Mat3 C_b_i(double t_s) const {
    const Mat3 C_n_i = exp_so3(earth_rate_n_rad_s(latitude_deg * kDegToRad) * t_s);
    Attitude now = vehicle;
    now.heading_deg += yaw_rate_deg_s * t_s;
    return C_n_i * dcm_from_attitude(now) * C_r_d(table(t_s)) * C_b_r;
  }
  // Feeds duration_s; the gyro sample of interval k is its exact rotation
  // increment / dt, plus bias and white noise of density noise (rad/s/sqrt(Hz)).
  // quantum_deg: encoder resolution (the angles the estimator is given are quantised).
  // at_cycle_ends: if given, the estimate at each whole cycle's end too.
  GyrocompassEstimate run(double duration_s, const Vec3& bias_b, double noise, std::mt19937_64* rng,
                          bool per_cycle_noise = false, double quantum_deg = 0.0,
                          std::vector<GyrocompassEstimate>* at_cycle_ends = nullptr) const {
    Gyrocompass gc(C_b_r, per_cycle_noise ? seq.cycle_s() : 0.0, latitude_deg * kDegToRad);
    auto measured = [&](double t) {
      TableAngles a = table(t);
      if (quantum_deg > 0.0) {
        const double q = quantum_deg * kDegToRad;
        a = {std::round(a.outer_z_rad / q) * q, std::round(a.inner_y_rad / q) * q};
      }
      return a;
    };
    const double dt = 1.0 / rate_hz;
    const long n = std::lround(duration_s * rate_hz);
    std::normal_distribution<double> unit(0.0, 1.0);
    // Gravity (up) in d: C_n_d e_up.
    const Vec3 f_d = dcm_from_attitude(vehicle).transpose() * Vec3(0, 0, 9.8);
    Mat3 C_prev = C_b_i(0.0);
    for (long k = 0; k < n; ++k) {
      const double t0 = static_cast<double>(k) * dt, t1 = static_cast<double>(k + 1) * dt;
      const Mat3 C_next = C_b_i(t1);
      Vec3 gyro = log_so3(C_prev.transpose() * C_next) / dt + bias_b;
      if (rng) gyro += Vec3(unit(*rng), unit(*rng), unit(*rng)) * (noise / std::sqrt(dt));
      const int cycles_before = gc.cycles();
      gc.add(gyro, measured(t0), measured(t1), dt);
      if (at_cycle_ends && gc.cycles() != cycles_before) at_cycle_ends->push_back(gc.estimate(f_d, 0.0));
      C_prev = C_next;
    }
    return gc.estimate(f_d, 0.0);
  }
};

TEST(Gyrocompass, LimitFormulaMatchesTheIssuesFigures) {
  // The issue's numbers: 0.009 deg/s/sqrt(Hz) at 30 deg: ~4.8 deg after 15 min, ~2.4 after 1 h.
  const double paper = 0.009 * kDegToRad;
  EXPECT_NEAR(gyrocompass_limit_deg(paper, 30.0, 900.0), 4.75, 0.05);
  EXPECT_NEAR(gyrocompass_limit_deg(paper, 30.0, 3600.0), 2.38, 0.03);
  // 0.1 deg/sqrt(h) = 0.1 / 60 deg/s/sqrt(Hz).
  EXPECT_NEAR(gyrocompass_limit_deg(0.1 / 60.0 * kDegToRad, 30.0, 900.0), 0.88, 0.01);
}

TEST(Gyrocompass, ErrorFreeInputGivesTheTrueHeading) {
  for (const double heading : {0.0, 45.0, 137.0, 200.0, 359.0}) {
    Rig rig;
    rig.vehicle.heading_deg = heading;
    const GyrocompassEstimate e = rig.run(3 * rig.seq.cycle_s(), Vec3::Zero(), 0.0, nullptr);
    ASSERT_TRUE(e.valid);
    EXPECT_NEAR(wrap_deg_180(e.heading_deg - heading), 0.0, 1e-6) << heading;
    const Vec3 w_ie_d = dcm_from_attitude(rig.vehicle).transpose() * earth_rate_n_rad_s(30.0 * kDegToRad);
    EXPECT_LT((e.w_ie_d_rad_s - w_ie_d).norm(), 1e-12);
  }
}

TEST(Gyrocompass, ConstantBiasIsCancelledAndEstimated) {
  Rig rig;
  // 15 deg/h per axis, different on each: 3x the horizontal Earth rate.
  const Vec3 bias = Vec3(15.0, -10.0, 12.0) * kDegPerHourToRadPerSec;
  // Also over a window that is not a whole number of cycles: the fit, not
  // the cancellation over a cycle, removes the bias.
  for (const double duration : {3 * rig.seq.cycle_s(), 2.4 * rig.seq.cycle_s()}) {
    const GyrocompassEstimate e = rig.run(duration, bias, 0.0, nullptr);
    ASSERT_TRUE(e.valid);
    // What is left is second order (bias x Earth rate x dt, the product of
    // two rotations), about 1e-4 deg with a 2 s step over part of a cycle.
    EXPECT_NEAR(wrap_deg_180(e.heading_deg - rig.vehicle.heading_deg), 0.0, 1e-3) << duration;
    EXPECT_LT((e.gyro_bias_b_rad_s - bias).norm(), 1e-3 * bias.norm()) << duration;
  }
}

// The spread over 100 runs of a sub-degree case (the heading error is linear
// there), and what the estimator reported.
struct MonteCarlo {
  double limit_deg, spread_deg, mean_deg, reported_deg, noise_est;
};
MonteCarlo monte_carlo(const Rig& rig, double noise, bool per_cycle_noise, double quantum_deg) {
  const double duration = 10 * rig.seq.cycle_s();
  std::mt19937_64 rng(7);
  const int runs = 100;
  double sum = 0.0, sum2 = 0.0, reported = 0.0, noise_est = 0.0;
  for (int r = 0; r < runs; ++r) {
    const GyrocompassEstimate e = rig.run(duration, Vec3(1e-4, -2e-4, 5e-5), noise, &rng, per_cycle_noise, quantum_deg);
    EXPECT_TRUE(e.valid);
    EXPECT_EQ(e.cycles, per_cycle_noise ? 10 : 0);
    const double err = wrap_deg_180(e.heading_deg - rig.vehicle.heading_deg);
    sum += err;
    sum2 += err * err;
    reported += e.sigma_deg / runs;
    noise_est += e.noise_rad_s_rthz / runs;
  }
  const double mean = sum / runs;
  return {gyrocompass_limit_deg(noise, rig.latitude_deg, duration), std::sqrt((sum2 - runs * mean * mean) / (runs - 1)),
          mean, reported, noise_est};
}

TEST(Gyrocompass, WhiteNoiseReachesTheRandomWalkLimitAndReportsIt) {
  Rig rig;
  rig.rate_hz = 20.0;
  const double noise = 2e-5;  // rad/s/sqrt(Hz)
  for (const bool per_cycle : {false, true}) {
    SCOPED_TRACE(per_cycle ? "noise from the per-cycle scatter" : "noise from the per-sample residuals");
    const MonteCarlo mc = monte_carlo(rig, noise, per_cycle, 0.0);
    // 100 runs give the spread to ~7 % (1-sigma): 25 % is 3.5 sigma.
    EXPECT_NEAR(mc.spread_deg / mc.limit_deg, 1.0, 0.25);
    EXPECT_LT(std::abs(mc.mean_deg), 0.4 * mc.limit_deg);  // 0.1 limit expected: 4 sigma
    // The reported sigma comes from the data: the noise, then the limit.
    // 10 cycles x 3 axes give the noise to ~13 % per run, ~1.3 % over 100.
    EXPECT_NEAR(mc.noise_est / noise, 1.0, per_cycle ? 0.06 : 0.01);
    // From the scatter of 10 cycles (27 degrees of freedom) it is widened
    // so that Student-t is as often within 3 sigma as a normal error (the
    // factor is checked against closed forms below).
    const double widened = per_cycle ? student_t_coverage_factor(27.0) : 1.0;
    EXPECT_NEAR(mc.reported_deg / (mc.limit_deg * widened), 1.0, per_cycle ? 0.08 : 0.05);
  }
}

// Student-t's CDF in closed form for 1, 2 and 3 degrees of freedom
// (Abramowitz and Stegun 26.7.3-4): as much of it beyond 3 x the factor as
// of a normal beyond 3 (0.26998 %), and the factor tends to 1.
TEST(Gyrocompass, CoverageFactorPutsAsMuchOfStudentTWithinThreeSigmaAsOfANormal) {
  const double pi = std::acos(-1.0);
  const std::array<std::function<double(double)>, 3> upper_tail = {
      [&](double t) { return 0.5 - std::atan(t) / pi; },
      [](double t) { return 0.5 - t / (2.0 * std::sqrt(2.0 + t * t)); },
      [&](double t) {
        const double x = t / std::sqrt(3.0);
        return 0.5 - (std::atan(x) + x / (1.0 + x * x)) / pi;
      }};
  const double normal_beyond_3 = std::erfc(3.0 / std::sqrt(2.0));
  for (int dof = 1; dof <= 3; ++dof) {
    const double f = student_t_coverage_factor(dof);
    EXPECT_NEAR(2.0 * upper_tail[static_cast<std::size_t>(dof - 1)](3.0 * f) / normal_beyond_3, 1.0, 1e-6) << dof;
  }
  EXPECT_NEAR(student_t_coverage_factor(1e7), 1.0, 1e-5);
  EXPECT_GT(student_t_coverage_factor(3), student_t_coverage_factor(12));
  EXPECT_TRUE(std::isinf(student_t_coverage_factor(0.0)));
}

// The estimates published from 2 cycles on get their noise from as few as
// 3 degrees of freedom. Over 2,000 runs (an 8 s cycle, 5 cycles, the
// daemon test's), each cycle's estimate must be beyond 3 of its 1-sigma as
// often as a normal error is, 0.27 % (5.4 runs; at most 16, 4.5 Poisson
// sigma above). With the variance factor nu / (nu - 2) alone it was 1.6 %
// from 2 cycles and 1.0-1.2 % from 3 and 4.
TEST(Gyrocompass, EstimatesFromFewCyclesAreBeyondThreeSigmaAsOftenAsANormalError) {
  Rig rig;
  rig.rate_hz = 20.0;
  rig.seq = motor::Sequencer{motor::RotaryScheme::paper16(0.5)};
  const double noise = 0.0002 * kDegToRad;  // rad/s/sqrt(Hz)
  constexpr int kRuns = 2000, kCycles = 5;
  std::mt19937_64 rng(11);
  std::array<int, kCycles + 1> beyond{}, seen{};
  int refused = 0;
  for (int r = 0; r < kRuns; ++r) {
    std::vector<GyrocompassEstimate> ends;
    rig.run(kCycles * rig.seq.cycle_s(), Vec3(1e-4, -2e-4, 5e-5), noise, &rng, true, 0.0, &ends);
    ASSERT_EQ(ends.size(), std::size_t{kCycles});
    for (const GyrocompassEstimate& e : ends) {
      // The turn gate (4 sigma of the Earth rate's two parts) may refuse a
      // few by chance: those publish no heading, which is honest.
      if (!e.valid) {
        ++refused;
        continue;
      }
      const auto k = static_cast<std::size_t>(e.cycles < 2 ? 1 : e.cycles);
      ++seen[k];
      beyond[k] += std::abs(wrap_deg_180(e.heading_deg - rig.vehicle.heading_deg)) > 3.0 * e.sigma_deg ? 1 : 0;
    }
  }
  EXPECT_LE(refused, 10) << "estimates refused as turned, of " << kRuns * kCycles;
  for (std::size_t k = 1; k <= kCycles; ++k) {
    EXPECT_GE(seen[k], kRuns - refused) << k << " cycles";
    EXPECT_LE(beyond[k], 16) << "of " << seen[k] << " estimates from " << k << " cycles";
    std::cout << "[ coverage ] " << k << " cycles: " << beyond[k] << " of " << seen[k] << " beyond 3 sigma\n";
  }
}

TEST(Gyrocompass, EncoderQuantisationDoesNotInflateTheCycleNoiseEstimate) {
  // 0.03 deg steps differ by up to 5e-4 rad from sample to sample: per
  // sample that is far above the gyro noise, but it telescopes, and at each
  // cycle end (home) it is zero.
  Rig rig;
  rig.rate_hz = 20.0;
  const double noise = 2e-5;
  const MonteCarlo mc = monte_carlo(rig, noise, true, 0.03);
  EXPECT_NEAR(mc.spread_deg / mc.limit_deg, 1.0, 0.25);
  EXPECT_NEAR(mc.noise_est / noise, 1.0, 0.06);
  EXPECT_NEAR(mc.reported_deg / mc.spread_deg, 1.0, 0.25);
}

TEST(Gyrocompass, RefusesNearThePoleAndWithoutABudget) {
  EXPECT_EQ(gyrocompass_refusal(60.0, 900.0), nullptr);
  EXPECT_EQ(gyrocompass_refusal(-80.0, 1.0), nullptr);
  ASSERT_NE(gyrocompass_refusal(85.0, 900.0), nullptr);
  EXPECT_NE(std::string(gyrocompass_refusal(-85.0, 900.0)).find("latitude"), std::string::npos);
  ASSERT_NE(gyrocompass_refusal(30.0, 0.0), nullptr);
  EXPECT_NE(gyrocompass_refusal(30.0, 900.0, -1.0), nullptr);
  EXPECT_NE(std::string(gyrocompass_refusal(30.0, 0.0)).find("budget"), std::string::npos);
  EXPECT_NE(gyrocompass_refusal(30.0, -5.0), nullptr);
  EXPECT_NE(gyrocompass_refusal(std::nan(""), 900.0), nullptr);
}

TEST(Gyrocompass, TooLittleDataIsNotAnEstimate) {
  Gyrocompass gc;
  EXPECT_FALSE(gc.estimate(Vec3(0, 0, 9.8), 0.0).valid);
  gc.add(Vec3::Zero(), {}, {}, 0.01);
  EXPECT_FALSE(gc.estimate(Vec3(0, 0, 9.8), 0.0).valid);
  EXPECT_EQ(gc.estimate(Vec3(0, 0, 9.8), 0.0).sigma_deg, 180.0);
}

// With the table held the bias is never turned around: Earth rate and bias
// cannot be told apart, and the estimator says so instead of fitting noise.
TEST(Gyrocompass, WithTheTableHeldThereIsNoHeading) {
  Rig rig;
  rig.table_held = true;
  std::mt19937_64 rng(7);
  const GyrocompassEstimate e =
      rig.run(3 * rig.seq.cycle_s(), Vec3(15.0, -10.0, 12.0) * kDegPerHourToRadPerSec, 0.009 * kDegToRad, &rng, true);
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.sigma_deg, 180.0);
  rig.table_held = false;  // the same data with the table turning: a heading
  EXPECT_TRUE(rig.run(3 * rig.seq.cycle_s(), Vec3::Zero(), 0.0, nullptr).valid);
}

}  // namespace

// A vehicle that turns while it gyrocompasses adds its rate to the Earth's,
// and a steady turn shows in no scatter: 0.01 deg/s of yaw (40 times the
// horizontal Earth rate here) over 5 cycles. The fit finds a rate that is
// not the Earth's (its vertical part 0.01 deg/s off) and gives no heading
// rather than one 1-sigma says is good; a yaw the gate lets through is one
// the 1-sigma covers.
TEST(Gyrocompass, AVehicleThatTurnsMeanwhileGivesNoHeading) {
  Rig rig;
  std::mt19937_64 rng(11);
  const double noise = 1e-5;
  const GyrocompassEstimate still = rig.run(5 * rig.seq.cycle_s(), Vec3::Zero(), noise, &rng, true);
  ASSERT_TRUE(still.valid);
  EXPECT_FALSE(still.vehicle_turned);
  rig.yaw_rate_deg_s = 0.01;
  const GyrocompassEstimate turning = rig.run(5 * rig.seq.cycle_s(), Vec3::Zero(), noise, &rng, true);
  EXPECT_TRUE(turning.vehicle_turned);
  EXPECT_FALSE(turning.valid);
  // Much slower, within the fit's own sigma of the Earth rate: a heading,
  // within 3 sigma of the vehicle's mean heading over the fit.
  rig.yaw_rate_deg_s = 2e-6;
  const GyrocompassEstimate creeping = rig.run(5 * rig.seq.cycle_s(), Vec3::Zero(), noise, &rng, true);
  ASSERT_TRUE(creeping.valid);
  const double mean_heading = rig.vehicle.heading_deg + rig.yaw_rate_deg_s * 2.5 * rig.seq.cycle_s();
  EXPECT_LT(std::abs(wrap_deg_180(creeping.heading_deg - mean_heading)), 3.0 * creeping.sigma_deg);
}
