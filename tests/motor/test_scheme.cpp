// Rotary scheme, profile, sequencer and table kinematics against docs/design.md sec. 4.2 and 5:
// table, closed forms and numerical differentiation.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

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

namespace {

// docs/design.md sec. 4.1 written out, C_r_d = Rz(az) Ry(ay), without core/frames.
Mat3 c_r_d_written_out(double az, double ay) {
  const double cz = std::cos(az), sz = std::sin(az), cy = std::cos(ay), sy = std::sin(ay);
  Mat3 m;
  m << cz * cy, -sz, cz * sy, sz * cy, cz, sz * sy, -sy, 0.0, cy;
  return m;
}

// The first-order error of sec. 5.5, phi(t) = -int C_r_d (b + dK w_b) dt,
// computed apart from motor/scheme_analysis and motor/kinematics: C_r_d
// written out, w_b = vee(C^T dC/dt) by central differences, the trapezoid
// rule on 16 sub-steps between the analysis's nodes (`t_s`, only the
// times). phi is linear in b and dK, so the integrals of C and of C e_i w_j
// are kept per node and any source is a combination of them.
struct IndependentBudget {
  std::vector<Mat3> int_C;                   // int C dt at each node
  std::vector<std::array<Mat3, 3>> int_C_w;  // [j]: column i is int C e_i w_j dt
  IndependentBudget(const RotaryScheme& scheme, const std::vector<double>& t_s) {
    const Sequencer seq(scheme);
    const double h = 1e-5;
    auto C = [&](double t) {
      const TableAngles a = seq.at(t).angles;
      return c_r_d_written_out(a.outer_z_rad, a.inner_y_rad);
    };
    auto integrands = [&](double t, Mat3& c, std::array<Mat3, 3>& cw) {
      c = C(t);
      const Mat3 W = c.transpose() * (C(t + h) - C(t - h)) / (2 * h);
      const Vec3 w(W(2, 1), W(0, 2), W(1, 0));
      for (int j = 0; j < 3; ++j) cw[j] = c * w[j];
    };
    Mat3 sum_C = Mat3::Zero(), c0, c1;
    std::array<Mat3, 3> sum_Cw{Mat3::Zero(), Mat3::Zero(), Mat3::Zero()}, cw0, cw1;
    int_C.push_back(sum_C);
    int_C_w.push_back(sum_Cw);
    integrands(t_s[0], c0, cw0);
    for (std::size_t k = 1; k < t_s.size(); ++k) {
      const int sub = 16;
      const double dt = (t_s[k] - t_s[k - 1]) / sub;
      for (int i = 1; i <= sub; ++i) {
        integrands(t_s[k - 1] + i * dt, c1, cw1);
        sum_C += 0.5 * dt * (c0 + c1);
        for (int j = 0; j < 3; ++j) sum_Cw[j] += 0.5 * dt * (cw0[j] + cw1[j]);
        c0 = c1;
        cw0 = cw1;
      }
      int_C.push_back(sum_C);
      int_C_w.push_back(sum_Cw);
    }
  }
  Vec3 phi(std::size_t node, const Vec3& b, const Mat3& dK) const {
    Vec3 p = -int_C[node] * b;
    for (int j = 0; j < 3; ++j) p -= int_C_w[node][j] * dK.col(j);
    return p;
  }
};

// The paper's gyro errors (docs/design.md sec. 6.2 and 6.5): 15 deg/h, 0.2 %, 0.6 deg.
Mat3 paper_dK() {
  const double m = 0.6 * kDegToRad;
  Mat3 dK;
  dK << 2e-3, -m, -m, -m, 2e-3, -m, -m, m, 2e-3;
  return dK;
}

}  // namespace

// The budget that `scheme-check` prints and the studies are held to
// (tests/sim/test_paper_studies.cpp), against the independent computation
// above: every unit response of analyse_scheme and the whole trajectory of
// propagate_first_order for the paper's errors. Both integrate smooth
// integrands (Simpson with 4 ms intervals, the trapezoid with 0.5 ms), so
// they agree to about 1e-8 of the response (measured: 5e-9 at worst, in a
// unit response's peak). The bound, 1e-6 of the response, leaves room for
// that; a transposed C_r_d (here or in core/frames) or the table rate's
// term with the wrong sign fails it by far (scripts/mutants.list).
TEST(SchemeAnalysis, BudgetMatchesAnIndependentComputation) {
  const RotaryScheme scheme = RotaryScheme::paper16();
  const ErrorTrajectory paper =
      propagate_first_order(scheme, Vec3::Constant(15.0 * kDegPerHourToRadPerSec), paper_dK());
  const IndependentBudget ind(scheme, paper.t_s);
  ASSERT_EQ(ind.int_C.size(), paper.phi_n_rad.size());

  double worst = 0.0, largest = 0.0;
  for (std::size_t k = 0; k < paper.t_s.size(); ++k) {
    const Vec3 p = ind.phi(k, Vec3::Constant(15.0 * kDegPerHourToRadPerSec), paper_dK());
    worst = std::max(worst, (paper.phi_n_rad[k] - p).cwiseAbs().maxCoeff());
    largest = std::max(largest, p.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest * kRadToDeg, 1.0) << "the paper's errors give peaks of 1.4-1.8 deg (sec. 5.5)";
  EXPECT_LT(worst, 1e-6 * largest) << "largest |phi| " << largest * kRadToDeg << " deg";

  const SchemeAnalysis a = analyse_scheme(scheme);
  EXPECT_LT((a.integral_C_r_d_s - ind.int_C.back()).cwiseAbs().maxCoeff(), 1e-6);
  auto check = [&](const ErrorResponse& r, const Vec3& b, const Mat3& dK) {
    Vec3 peak = Vec3::Zero();
    for (std::size_t k = 0; k < ind.int_C.size(); ++k) peak = peak.cwiseMax(ind.phi(k, b, dK).cwiseAbs() * kRadToDeg);
    const Vec3 end = ind.phi(ind.int_C.size() - 1, b, dK) * kRadToDeg;
    const double tol = 1e-6 * peak.maxCoeff();
    for (int n = 0; n < 3; ++n) {
      EXPECT_NEAR(r.peak_abs[n], peak[n], tol) << r.source << " axis " << n;
      EXPECT_NEAR(r.end_of_cycle[n], end[n], tol) << r.source << " axis " << n;
    }
  };
  ASSERT_EQ(a.bias.size(), 3u);
  ASSERT_EQ(a.dK.size(), 9u);
  for (int j = 0; j < 3; ++j) check(a.bias[j], Vec3::Unit(j) * kDegPerHourToRadPerSec, Mat3::Zero());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Mat3 dK = Mat3::Zero();
      dK(i, j) = 1e-3;
      check(a.dK[3 * i + j], Vec3::Zero(), dK);
    }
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
