// Frames and conventions against closed forms and Eigen's own rotations.
#include <gtest/gtest.h>

#include <random>

#include "core/frames.hpp"
#include "estimator/ahrs.hpp"

using namespace rotahrs;

TEST(Frames, ElementaryRotationsTurnCounterClockwise) {
  EXPECT_TRUE((Rz(kPi / 2) * Vec3::UnitX()).isApprox(Vec3::UnitY(), 1e-15));
  EXPECT_TRUE((Rx(kPi / 2) * Vec3::UnitY()).isApprox(Vec3::UnitZ(), 1e-15));
  EXPECT_TRUE((Ry(kPi / 2) * Vec3::UnitZ()).isApprox(Vec3::UnitX(), 1e-15));
  for (double a : {0.3, -1.2, 2.9}) {
    EXPECT_TRUE(Rz(a).isApprox(Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(), 1e-15));
    EXPECT_TRUE(Rx(a).isApprox(Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(), 1e-15));
    EXPECT_TRUE(Ry(a).isApprox(Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(), 1e-15));
  }
}

TEST(Frames, SkewIsTheCrossProduct) {
  const Vec3 a(0.3, -2.0, 1.5), b(-0.7, 0.1, 4.0);
  EXPECT_TRUE((skew(a) * b).isApprox(a.cross(b), 1e-15));
}

TEST(Frames, HeadingIsClockwiseFromNorth) {
  // A vehicle heading east has its forward axis (d y) along n x (east).
  const Mat3 C = dcm_from_attitude({0.0, 0.0, 90.0});
  EXPECT_TRUE((C * Vec3::UnitY()).isApprox(Vec3::UnitX(), 1e-15));
  // Nose up by 10 deg: forward axis gains an up component sin(10 deg).
  const Mat3 P = dcm_from_attitude({10.0, 0.0, 0.0});
  EXPECT_NEAR((P * Vec3::UnitY()).z(), std::sin(10.0 * kDegToRad), 1e-15);
  // Right wing down (positive roll about forward y): the right axis dips.
  const Mat3 R = dcm_from_attitude({0.0, 10.0, 0.0});
  EXPECT_NEAR((R * Vec3::UnitX()).z(), -std::sin(10.0 * kDegToRad), 1e-15);
}

TEST(Frames, EulerRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pitch(-85.0, 85.0), roll(-179.0, 179.0), heading(0.0, 359.999);
  for (int i = 0; i < 2000; ++i) {
    const Attitude a{pitch(rng), roll(rng), heading(rng)};
    const Attitude b = attitude_from_dcm(dcm_from_attitude(a));
    EXPECT_NEAR(a.pitch_deg, b.pitch_deg, 1e-9);
    EXPECT_NEAR(a.roll_deg, b.roll_deg, 1e-9);
    EXPECT_NEAR(wrap_deg_180(a.heading_deg - b.heading_deg), 0.0, 1e-9);
    EXPECT_GE(b.heading_deg, 0.0);
    EXPECT_LT(b.heading_deg, 360.0);
  }
}

TEST(Frames, WrapAndHeadingRanges) {
  EXPECT_DOUBLE_EQ(wrap_deg_180(190.0), -170.0);
  EXPECT_DOUBLE_EQ(wrap_deg_180(-190.0), 170.0);
  EXPECT_DOUBLE_EQ(wrap_deg_180(180.0), -180.0);
  EXPECT_DOUBLE_EQ(heading_deg_from_yaw(1e-18), 0.0);
  EXPECT_NEAR(heading_deg_from_yaw(kPi / 2), 270.0, 1e-12);
}

TEST(Frames, EarthRateAndGravityClosedForms) {
  const Vec3 w = earth_rate_n_rad_s(30.0 * kDegToRad);
  EXPECT_DOUBLE_EQ(w.x(), 0.0);
  EXPECT_NEAR(w.y(), 7.2921151467e-5 * std::sqrt(3.0) / 2.0, 1e-18);
  EXPECT_NEAR(w.z(), 7.2921151467e-5 * 0.5, 1e-18);
  // WGS-84 normal gravity: 9.7803253359 at the equator, 9.8321849378 at the poles.
  EXPECT_NEAR(normal_gravity_m_s2(0.0), 9.7803253359, 1e-9);
  EXPECT_NEAR(normal_gravity_m_s2(kPi / 2), 9.8321849378, 1e-9);
}

TEST(Frames, RotationVectorMatchesAngleAxis) {
  for (double a : {0.0, 1e-9, 1e-4, 0.02, 0.031, 0.5, 3.0}) {
    const Vec3 axis = Vec3(0.2, -0.5, 0.8).normalized();
    const Quat q = quat_from_rotation_vector(a * axis);
    const Quat ref(Eigen::AngleAxisd(a, axis));
    EXPECT_NEAR(q.w(), ref.w(), 3e-16) << a;
    EXPECT_TRUE(q.vec().isApprox(ref.vec(), 1e-14) || a == 0.0) << a;
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  }
}

TEST(Frames, TableGeometry) {
  // Outer z by 90 deg then inner y by 90 deg: the IMU's z axis ends along d x.
  const Mat3 C = C_r_d({kPi / 2, kPi / 2});
  EXPECT_TRUE((C * Vec3::UnitZ()).isApprox(Vec3(0, 1, 0), 1e-15));
  EXPECT_TRUE((C * Vec3::UnitY()).isApprox(Vec3(-1, 0, 0), 1e-15));
}

TEST(Levelling, RecoversPitchAndRollFromGravity) {
  for (const Attitude a : {Attitude{5.0, -3.0, 0.0}, Attitude{-20.0, 40.0, 0.0}, Attitude{0.0, 170.0, 0.0}}) {
    const Vec3 f_b = dcm_from_attitude(a).transpose() * Vec3(0, 0, 9.81);
    const Euler e = level_from_accel(f_b);
    EXPECT_NEAR(e.pitch_rad * kRadToDeg, a.pitch_deg, 1e-12);
    EXPECT_NEAR(e.roll_rad * kRadToDeg, a.roll_deg, 1e-12);
  }
}

TEST(Ahrs, AlignGivesTheVehicleItsHeadingAtAnyTableAngle) {
  AhrsSettings s;
  s.C_b_r = Rx(0.01) * Ry(-0.02);
  Ahrs ahrs(s);
  const Attitude truth{3.0, -4.0, 123.0};
  const TableAngles table{1.1, -0.7};
  // What the IMU senses at rest on that vehicle with the table at those angles.
  const Mat3 C_b_n = dcm_from_attitude(truth) * C_r_d(table) * s.C_b_r;
  ahrs.align(C_b_n.transpose() * Vec3(0, 0, 9.8), truth.heading_deg, table);
  const Attitude got = ahrs.vehicle_attitude(table);
  EXPECT_NEAR(got.pitch_deg, truth.pitch_deg, 1e-9);
  EXPECT_NEAR(got.roll_deg, truth.roll_deg, 1e-9);
  EXPECT_NEAR(got.heading_deg, truth.heading_deg, 1e-9);
}
