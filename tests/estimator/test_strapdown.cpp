// Strapdown update against closed-form attitude histories.
#include <gtest/gtest.h>

#include <cmath>

#include "estimator/strapdown.hpp"

using namespace rotahrs;

namespace {

double angle_between(const Quat& a, const Quat& b) { return a.angularDistance(b); }

// Mean of a rate function over [t0, t1] by 5-point Gauss-Legendre.
template <class F>
Vec3 mean_rate(F w, double t0, double t1) {
  static const double x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
  static const double wt[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                               0.2369268850561891};
  const double mid = 0.5 * (t0 + t1), half = 0.5 * (t1 - t0);
  Vec3 s = Vec3::Zero();
  for (int i = 0; i < 5; ++i) s += wt[i] * w(mid + x[i] * half);
  return s / 2.0;
}

}  // namespace

TEST(Strapdown, ConstantRateMatchesClosedFormWithEarthRate) {
  // Constant body rate and constant Earth rate in n: exactly
  //   q_b_n(t) = q(-w_ie t) (x) q0 (x) q(w t).
  StrapdownSettings s;
  s.latitude_deg = 45.0;
  Strapdown sd(s);
  const Quat q0(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()));
  sd.reset(q0);
  const Vec3 w_b(0.3, -0.2, 0.5);  // rad/s
  const double dt = 0.01;
  const int n = 100000;  // 1000 s
  for (int k = 0; k < n; ++k) sd.update(w_b, dt);
  const double t = n * dt;
  const Vec3 w_ie = earth_rate_n_rad_s(45.0 * kDegToRad);
  const Quat truth = Quat(Eigen::AngleAxisd(-w_ie.norm() * t, w_ie.normalized())) * q0 *
                     Quat(Eigen::AngleAxisd(w_b.norm() * t, w_b.normalized()));
  EXPECT_LT(angle_between(sd.q_b_n(), truth), 1e-9);
  EXPECT_NEAR(sd.q_b_n().norm(), 1.0, 1e-15);
}

TEST(Strapdown, ConingMotionMatchesClosedForm) {
  // Classical coning: the body axis z sweeps a cone of half-angle beta at
  // frequency f. q(t) = [cos(b/2), sin(b/2) cos(Wt), sin(b/2) sin(Wt), 0];
  // body rate w = 2 vec(q* (x) dq/dt), plus the Earth rate seen in b.
  const double beta = 2.0 * kDegToRad, W = 2.0 * kPi * 5.0;
  auto q_of = [&](double t) {
    return Quat(std::cos(beta / 2), std::sin(beta / 2) * std::cos(W * t), std::sin(beta / 2) * std::sin(W * t), 0.0);
  };
  StrapdownSettings s;
  s.latitude_deg = 30.0;
  const Vec3 w_ie = earth_rate_n_rad_s(30.0 * kDegToRad);
  auto w_ib_b = [&](double t) {
    const Quat q = q_of(t);
    const Quat dq(0.0, -std::sin(beta / 2) * W * std::sin(W * t), std::sin(beta / 2) * W * std::cos(W * t), 0.0);
    const Quat w = q.conjugate() * dq;
    return Vec3(2.0 * w.vec() + q.conjugate() * w_ie);
  };
  const double dt = 0.01, T = 60.0;
  const int n = static_cast<int>(T / dt);
  double err_corrected = 0.0, err_plain = 0.0;
  for (bool coning : {true, false}) {
    s.coning_correction = coning;
    Strapdown sd(s);
    sd.reset(q_of(0.0));
    for (int k = 0; k < n; ++k) sd.update(mean_rate(w_ib_b, k * dt, (k + 1) * dt), dt);
    (coning ? err_corrected : err_plain) = angle_between(sd.q_b_n(), q_of(n * dt));
  }
  // Closed forms per step (x = W dt): the true coning is
  // 2 sin^2(b/2) (x - sin x); the uncorrected algorithm misses all of it,
  // sin^2(b/2) x^3 / 3 to leading order; the (1/12) correction leaves
  // sin^2(b/2) x^5 / 15.
  const double x = W * dt, s2 = std::pow(std::sin(beta / 2), 2);
  EXPECT_NEAR(err_plain / (n * s2 * std::pow(x, 3) / 3.0), 1.0, 0.03);
  EXPECT_NEAR(err_corrected / (n * s2 * std::pow(x, 5) / 15.0), 1.0, 0.1);
}

TEST(Strapdown, ResetForgetsThePreviousIncrement) {
  Strapdown a(StrapdownSettings{}), b(StrapdownSettings{});
  a.update(Vec3(1, 0, 0), 0.01);
  a.reset(Quat::Identity());
  b.reset(Quat::Identity());
  a.update(Vec3(0, 1, 0), 0.01);
  b.update(Vec3(0, 1, 0), 0.01);
  EXPECT_LT(angle_between(a.q_b_n(), b.q_b_n()), 1e-15);
}
