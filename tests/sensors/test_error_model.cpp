// Error-model statistics against their definitions.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sensors/error_model.hpp"

using namespace rotahrs;
using namespace rotahrs::sensors;

TEST(ErrorModel, ConstantBiasScaleFactorAndMisalignmentAreExact) {
  TriadErrorSettings s;
  s.bias = Vec3(1e-4, -2e-4, 3e-4);
  s.dK << 2e-3, 1e-2, -1e-2, 0.0, -1e-3, 5e-3, 0.0, 0.0, 0.0;
  TriadErrorModel m(s, 1);
  const Vec3 w(0.5, -0.2, 0.1);
  EXPECT_TRUE(m.apply(w, 0.01).isApprox((Mat3::Identity() + s.dK) * w + s.bias, 1e-15));
}

TEST(ErrorModel, SameSeedSameSequence) {
  TriadErrorSettings s;
  s.noise_density = 1e-3;
  s.drift_sigma = 1e-4;
  TriadErrorModel a(s, 42), b(s, 42), c(s, 43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 x = a.apply(Vec3::Zero(), 0.01), y = b.apply(Vec3::Zero(), 0.01), z = c.apply(Vec3::Zero(), 0.01);
    ASSERT_EQ(x, y);
    differs |= (x != z);
  }
  EXPECT_TRUE(differs);
}

TEST(ErrorModel, GaussMarkovVarianceAndCorrelation) {
  TriadErrorSettings s;
  s.drift_sigma = 2.0;
  s.drift_tau_s = 5.0;
  const double dt = 0.1;
  const int lag = static_cast<int>(s.drift_tau_s / dt);
  TriadErrorModel m(s, 9);
  const int n = 400000;
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[i] = m.apply(Vec3::Zero(), dt).x();
  double var = 0.0, cov = 0.0;
  for (int i = 0; i < n; ++i) var += x[i] * x[i];
  for (int i = 0; i + lag < n; ++i) cov += x[i] * x[i + lag];
  var /= n;
  cov /= (n - lag);
  // ~8000 correlation times: relative standard error of the variance ~ 2 %.
  EXPECT_NEAR(var, 4.0, 0.4);
  EXPECT_NEAR(cov / var, std::exp(-1.0), 0.05);
}

TEST(ErrorModel, AngleRandomWalkGrowsAsNSqrtT) {
  // White rate noise N integrates into an angle with sigma N sqrt(t).
  TriadErrorSettings s;
  s.noise_density = 0.009 * kDegToRad;  // rad/s/sqrt(Hz)
  const double dt = 0.01, t = 100.0;
  const int runs = 400, n = static_cast<int>(t / dt);
  double sum2 = 0.0;
  for (int r = 0; r < runs; ++r) {
    TriadErrorModel m(s, derive_seed(5, static_cast<std::uint64_t>(r)));
    double angle = 0.0;
    for (int k = 0; k < n; ++k) angle += m.apply(Vec3::Zero(), dt).z() * dt;
    sum2 += angle * angle;
  }
  const double sigma = std::sqrt(sum2 / runs);
  const double expected = s.noise_density * std::sqrt(t);
  EXPECT_NEAR(sigma / expected, 1.0, 0.1);  // 400 runs: ~3.5 % standard error
}

TEST(ErrorModel, ScaleFactorNoiseIsUniformWithinItsWidth) {
  TriadErrorSettings s;
  s.sf_noise_half_width = 0.0025;
  TriadErrorModel m(s, 3);
  const Vec3 w(1.0, 0.0, 0.0);
  double sum2 = 0.0, max_abs = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double e = m.apply(w, 0.01).x() - 1.0;
    sum2 += e * e;
    max_abs = std::max(max_abs, std::abs(e));
  }
  EXPECT_LE(max_abs, 0.0025);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.0025 / std::sqrt(3.0), 2e-5);
}

TEST(Encoder, QuantisesToItsResolution) {
  const double q = 0.03 * kDegToRad;
  EXPECT_DOUBLE_EQ(quantise_angle_rad(0.014 * kDegToRad, 0.03), 0.0);
  EXPECT_NEAR(quantise_angle_rad(0.016 * kDegToRad, 0.03), q, 1e-18);
  EXPECT_NEAR(quantise_angle_rad(-90.001 * kDegToRad, 0.03), -3000 * q, 1e-15);
  EXPECT_DOUBLE_EQ(quantise_angle_rad(0.1234, 0.0), 0.1234);
}
