// Rotary scheme, profile, sequencer and table kinematics against docs/design.md sec. 4.2 and 5:
// table, closed forms and numerical differentiation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "motor/kinematics.hpp"
#include "motor/moves.hpp"
#include "motor/scheme.hpp"
#include "motor/scheme_analysis.hpp"

using namespace rotahrs;
using namespace rotahrs::motor;

TEST(Scheme, Paper16FollowsTheBriefsTable) {
  // (az, ay) after each step, deg: docs/design.md sec. 5.2.
  const double after[16][2] = {{180, 0},  {180, 180},   {0, 180},  {0, 0}, {0, 180},  {180, 180},   {180, 0},  {0, 0},
                               {-180, 0}, {-180, -180}, {0, -180}, {0, 0}, {0, -180}, {-180, -180}, {-180, 0}, {0, 0}};
  const Sequencer seq(RotaryScheme::paper16());
  EXPECT_DOUBLE_EQ(seq.cycle_s(), 128.0);
  for (int i = 0; i < 16; ++i) {
    const GimbalState g = seq.at(8.0 * (i + 1) - 1e-9);
    EXPECT_NEAR(g.angles.outer_z_rad * kRadToDeg, after[i][0], 1e-6) << "step " << i + 1;
    EXPECT_NEAR(g.angles.inner_y_rad * kRadToDeg, after[i][1], 1e-6) << "step " << i + 1;
    // Never more than half a turn: cables stay unwound.
    EXPECT_LE(std::abs(g.angles.outer_z_rad), kPi + 1e-12);
    EXPECT_LE(std::abs(g.angles.inner_y_rad), kPi + 1e-12);
  }
}

TEST(Profile, RaisedCosineClosedForm) {
  EXPECT_DOUBLE_EQ(raised_cosine(0.0).fraction, 0.0);
  EXPECT_DOUBLE_EQ(raised_cosine(1.0).fraction, 1.0);
  EXPECT_NEAR(raised_cosine(0.5).fraction, 0.5, 1e-15);
  EXPECT_NEAR(raised_cosine(0.0).d_fraction_du, 0.0, 1e-15);
  EXPECT_NEAR(raised_cosine(1.0).d_fraction_du, 0.0, 1e-15);
  // Peak rate for 180 deg in 8 s is 2 * 180 / 8 = 45 deg/s at mid-step.
  const Sequencer seq(RotaryScheme::paper16());
  EXPECT_NEAR(seq.at(4.0).outer_z_rate_rad_s * kRadToDeg, 45.0, 1e-9);
}

TEST(Sequencer, RatesMatchNumericalDifferentiation) {
  const Sequencer seq(RotaryScheme::paper16());
  const double h = 1e-5;
  for (double t = 0.37; t < 300.0; t += 3.1) {
    const GimbalState a = seq.at(t - h), b = seq.at(t + h), g = seq.at(t);
    EXPECT_NEAR(g.outer_z_rate_rad_s, (b.angles.outer_z_rad - a.angles.outer_z_rad) / (2 * h), 1e-7) << t;
    EXPECT_NEAR(g.inner_y_rate_rad_s, (b.angles.inner_y_rad - a.angles.inner_y_rad) / (2 * h), 1e-7) << t;
  }
  // Periodic.
  const GimbalState g1 = seq.at(17.3), g2 = seq.at(17.3 + 3 * 128.0);
  EXPECT_NEAR(g1.angles.outer_z_rad, g2.angles.outer_z_rad, 1e-12);
  EXPECT_EQ(g2.cycle, 3u);
}

TEST(Profile, SecondDerivativeAndIntegralMatchNumerics) {
  const double h = 1e-5;
  for (double u = 0.013; u < 1.0; u += 0.0371) {
    const ProfilePoint p = raised_cosine(u);
    EXPECT_NEAR(p.d2_fraction_du2, (raised_cosine(u + h).d_fraction_du - raised_cosine(u - h).d_fraction_du) / (2 * h),
                1e-8)
        << u;
    // Simpson on [0, u]: error u^5 max|f''''| / (180 n^4) with |f''''| <= (2 pi)^3, below 1e-13 for n = 2000.
    const int n = 2000;
    double simpson = raised_cosine(0.0).fraction + p.fraction;
    for (int i = 1; i < n; ++i) simpson += (i % 2 ? 4.0 : 2.0) * raised_cosine(u * i / n).fraction;
    EXPECT_NEAR(p.fraction_integral, simpson * u / (3.0 * n), 1e-12) << u;
  }
  EXPECT_NEAR(raised_cosine(1.0).fraction_integral, 0.5, 1e-15);
}

TEST(Sequencer, AccelerationsMatchNumericalDifferentiation) {
  const Sequencer seq(RotaryScheme::paper16());
  const double h = 1e-5;
  for (double t = 0.37; t < 300.0; t += 3.1) {
    const GimbalState a = seq.at(t - h), b = seq.at(t + h), g = seq.at(t);
    EXPECT_NEAR(g.outer_z_accel_rad_s2, (b.outer_z_rate_rad_s - a.outer_z_rate_rad_s) / (2 * h), 1e-7) << t;
    EXPECT_NEAR(g.inner_y_accel_rad_s2, (b.inner_y_rate_rad_s - a.inner_y_rate_rad_s) / (2 * h), 1e-7) << t;
  }
  MovePlan plan({0.0, 0.0});
  plan.move_to({1.0, -2.0}, 5.0);
  for (double t = 0.21; t < 5.0; t += 0.43) {
    const GimbalState a = plan.at(t - h), b = plan.at(t + h), g = plan.at(t);
    EXPECT_NEAR(g.outer_z_accel_rad_s2, (b.outer_z_rate_rad_s - a.outer_z_rate_rad_s) / (2 * h), 1e-7) << t;
    EXPECT_NEAR(g.inner_y_accel_rad_s2, (b.inner_y_rate_rad_s - a.inner_y_rate_rad_s) / (2 * h), 1e-7) << t;
  }
  EXPECT_EQ(plan.at(6.0).outer_z_accel_rad_s2, 0.0);
}

// The estimator's bound on a table-angle lookup rests on these tops: the
// largest acceleration found by numerical differentiation over a scheme
// of mixed steps, and over moves of every size at a peak rate.
TEST(Sequencer, TopAccelerationsAreTheLargestFoundNumerically) {
  // The quicker small turns, not the larger ones, are the fastest to accelerate.
  RotaryScheme scheme;
  scheme.steps = {{Gimbal::kOuterZ, +1, 90.0, 0.4, 0.0},
                  {Gimbal::kInnerY, +1, 180.0, 0.7, 0.1},
                  {Gimbal::kOuterZ, -1, 90.0, 0.4, 0.0},
                  {Gimbal::kInnerY, -1, 180.0, 0.7, 0.0}};
  const Sequencer seq(scheme);
  const double h = 1e-6;
  double seen = 0.0;
  for (double t = 0.0; t < scheme.cycle_s(); t += 1e-4) {
    const GimbalState a = seq.at(t - h), b = seq.at(t + h);
    seen = std::max({seen, std::abs(b.outer_z_rate_rad_s - a.outer_z_rate_rad_s) / (2 * h),
                     std::abs(b.inner_y_rate_rad_s - a.inner_y_rate_rad_s) / (2 * h)});
  }
  EXPECT_NEAR(seen, scheme.accel_max_rad_s2(), 1e-3 * seen);
  const double peak_rate = 0.8;  // rad/s
  double seen_moves = 0.0;
  for (double travel = 0.01; travel < 3.0; travel *= 1.07) {
    MovePlan plan({0.0, 0.0});
    const double duration_s = move_duration_s({0.0, 0.0}, {travel, 0.0}, peak_rate);
    plan.move_to({travel, 0.0}, duration_s);
    for (double t = 0.0; t < duration_s; t += duration_s / 400.0) {
      const GimbalState a = plan.at(t - h), b = plan.at(t + h);
      seen_moves = std::max(seen_moves, std::abs(b.outer_z_rate_rad_s - a.outer_z_rate_rad_s) / (2 * h));
    }
  }
  EXPECT_LE(seen_moves, move_accel_max_rad_s2(peak_rate) * (1.0 + 1e-6));
  EXPECT_GT(seen_moves, 0.98 * move_accel_max_rad_s2(peak_rate));
}

TEST(Sequencer, TurnEndIsWhereTheRateReturnsToZero) {
  // The scheme of docs/design.md sec. 5.2: 8 s turns back to back, so every turn ends on a multiple of 8 s.
  const Sequencer seq(RotaryScheme::paper16());
  EXPECT_DOUBLE_EQ(seq.turn_end_s(3.0), 8.0);
  EXPECT_DOUBLE_EQ(seq.turn_end_s(8.0), 8.0) << "at a step boundary the table is at rest";
  EXPECT_DOUBLE_EQ(seq.turn_end_s(127.5), 128.0);
  EXPECT_DOUBLE_EQ(seq.turn_end_s(128.0 * 3 + 12.0), 128.0 * 3 + 16.0);
  for (double t = 0.3; t < 260.0; t += 7.7) {
    const double end = seq.turn_end_s(t);
    EXPECT_GE(end, t);
    EXPECT_LE(end - t, 8.0);
    const GimbalState g = seq.at(end);
    EXPECT_NEAR(g.outer_z_rate_rad_s, 0.0, 1e-9) << t;
    EXPECT_NEAR(g.inner_y_rate_rad_s, 0.0, 1e-9) << t;
  }
  // With a dwell after each turn, a time in the dwell is already at rest.
  const Sequencer dwelling(RotaryScheme::parse({"z+", "z-"}, 180.0, 4.0, 1.0));
  EXPECT_DOUBLE_EQ(dwelling.turn_end_s(2.0), 4.0);
  EXPECT_DOUBLE_EQ(dwelling.turn_end_s(4.5), 4.5);
  EXPECT_DOUBLE_EQ(dwelling.turn_end_s(6.0), 9.0);
}

TEST(Kinematics, BodyRateMatchesNumericalDifferentiation) {
  // w_db_b = vee(C_b_d^T dC_b_d/dt), C_b_d = C_r_d C_b_r.
  const Sequencer seq(RotaryScheme::paper16());
  const Mat3 C_b_r = Rx(0.01) * Ry(-0.015) * Rz(0.02);
  const double h = 1e-5;
  for (double t = 0.5; t < 128.0; t += 1.7) {
    const Mat3 Ca = C_r_d(seq.at(t - h).angles) * C_b_r, Cb = C_r_d(seq.at(t + h).angles) * C_b_r;
    const Mat3 C = C_r_d(seq.at(t).angles) * C_b_r;
    const Mat3 W = C.transpose() * (Cb - Ca) / (2 * h);
    const Vec3 numeric(W(2, 1), W(0, 2), W(1, 0));
    EXPECT_LT((table_body_rate_rad_s(seq.at(t), C_b_r) - numeric).norm(), 1e-7) << t;
  }
}

TEST(Kinematics, TableAccelerationMatchesNumericalDifferentiation) {
  // Both gimbals at once, so the inner turn also turns the outer rate in r.
  MovePlan plan({0.3, -0.2});
  plan.move_to({2.0, 1.5}, 4.0);
  const double h = 1e-5;
  for (double t = 0.11; t < 4.0; t += 0.37) {
    const Vec3 numeric = (table_rate_r_rad_s(plan.at(t + h)) - table_rate_r_rad_s(plan.at(t - h))) / (2 * h);
    EXPECT_LT((table_accel_r_rad_s2(plan.at(t)) - numeric).norm(), 1e-7) << t;
  }
}

TEST(SchemeAnalysis, CycleIntegralVanishesAndErrorTermsCancel) {
  const SchemeAnalysis a = analyse_scheme(RotaryScheme::paper16());
  EXPECT_LT(a.integral_C_r_d_s.cwiseAbs().maxCoeff(), 1e-9);
  for (const auto& r : a.bias) EXPECT_LT(r.end_of_cycle.cwiseAbs().maxCoeff(), 1e-9) << r.source;
  for (const auto& r : a.dK) EXPECT_LT(r.end_of_cycle.cwiseAbs().maxCoeff(), 1e-9) << r.source;
  // Closed form for a scale-factor error on the gimbal axis: the first z
  // step (180 deg) tilts nothing but turns heading by dK * pi, so dK[z][z]
  // = 1e-3 peaks at 1e-3 * 180 deg in U.
  EXPECT_NEAR(a.dK[8].peak_abs.z(), 0.18, 1e-9);
}

TEST(SchemeAnalysis, AOneWaySchemeDoesNotCancel) {
  // z+ z- only: the integral of C_r_d over the cycle does not vanish, so a
  // bias is not cancelled; the analysis must show it.
  RotaryScheme s = RotaryScheme::parse({"z+", "z-"}, 180.0, 8.0, 0.0);
  const SchemeAnalysis a = analyse_scheme(s);
  EXPECT_GT(a.integral_C_r_d_s.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(a.bias[2].end_of_cycle.cwiseAbs().maxCoeff(), 1e-3);  // z bias stays
}

TEST(Scheme, RejectsBadDefinitions) {
  EXPECT_THROW(RotaryScheme::parse({"z+", "x-"}, 180, 8, 0), std::invalid_argument);
  EXPECT_THROW(RotaryScheme::parse({"z"}, 180, 8, 0), std::invalid_argument);
  EXPECT_NE(RotaryScheme::parse({"z+", "y+"}, 180, 8, 0).validate().find("does not return"), std::string::npos);
  EXPECT_NE(RotaryScheme{}.validate().find("no steps"), std::string::npos);
  EXPECT_NE(RotaryScheme::parse({"z+", "z-"}, 180, 0, 0).validate().find("duration_s"), std::string::npos);
  EXPECT_THROW(Sequencer(RotaryScheme{}), std::invalid_argument);
}
