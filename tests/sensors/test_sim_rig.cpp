// The simulated rig's truth is self-consistent: the rates it reports are the
// derivatives of the attitudes it reports (numerical differentiation), the
// specific force of a vehicle that does not translate is gravity seen in the
// body, and the interval means are those of the rates and forces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sensors/sim_rig.hpp"

using namespace rotahrs;
using namespace rotahrs::sensors;

namespace {

// w_nb_b from C_b_n(t +- h) by central differences.
Vec3 numeric_body_rate(const SimRig& rig, double t, double h) {
  const Mat3 C = rig.at(t).C_b_n;
  const Mat3 W = C.transpose() * (rig.at(t + h).C_b_n - rig.at(t - h).C_b_n) / (2 * h);
  return {W(2, 1), W(0, 2), W(1, 0)};
}

void expect_consistent(const SimRig& rig, double latitude_deg, double t_end) {
  const Vec3 w_ie_n = earth_rate_n_rad_s(latitude_deg * kDegToRad);
  for (double t = 0.3; t < t_end; t += 2.3) {
    const RigState s = rig.at(t);
    const Vec3 expected = numeric_body_rate(rig, t, 1e-5) + s.C_b_n.transpose() * w_ie_n;
    EXPECT_LT((s.w_ib_b_rad_s - expected).norm(), 1e-7) << "t = " << t;
    EXPECT_TRUE(s.f_b_m_s2.isApprox(s.C_b_n.transpose() * Vec3(0, 0, rig.gravity_m_s2()), 1e-14));
  }
}

// ideal_imu's 3-point Gauss-Legendre means against the midpoint rule with
// 2000 points (error ~ h^2 f'' / 24, far below the bound).
void expect_means_match_fine_quadrature(const SimRig& rig) {
  for (double t0 : {0.0, 2.21, 3.0, 9.99, 100.0}) {
    const double t1 = t0 + 0.01;
    Vec3 gyro = Vec3::Zero(), accel = Vec3::Zero();
    const int n = 2000;
    for (int i = 0; i < n; ++i) {
      const RigState s = rig.at(t0 + (i + 0.5) * (t1 - t0) / n);
      gyro += s.w_ib_b_rad_s;
      accel += s.f_b_m_s2;
    }
    const IdealImu imu = rig.ideal_imu(t0, t1);
    EXPECT_LT((imu.gyro_rad_s - gyro / n).norm(), 1e-10) << t0;
    EXPECT_LT((imu.accel_m_s2 - accel / n).norm(), 1e-10) << t0;
  }
}

}  // namespace

TEST(SimRig, RotatingTableOnASwingingVehicle) {
  VehicleMotionSettings m;
  m.kind = VehicleMotionSettings::Kind::kSwing;
  m.initial = {2.0, -1.0, 30.0};
  RigSettings r;
  r.C_b_r = Rx(0.01) * Rz(-0.02);
  const motor::Sequencer seq(motor::RotaryScheme::paper16());
  expect_consistent(SimRig(r, VehicleMotion(m), table_following(seq)), r.latitude_deg, 140.0);
}

TEST(SimRig, ScriptedVehicleWithTableAtZero) {
  VehicleMotionSettings m;
  m.kind = VehicleMotionSettings::Kind::kScript;
  m.waypoints = {{0.0, {0, 0, 350}}, {20.0, {5, -10, 20}}, {50.0, {-3, 4, 200}}};
  RigSettings r;
  r.latitude_deg = -40.0;
  expect_consistent(SimRig(r, VehicleMotion(m), table_held_at_zero()), r.latitude_deg, 60.0);
  // The script passes through its waypoints, the short way round in heading.
  const Attitude a = attitude_from_dcm(VehicleMotion(m).at(20.0).C_d_n);
  EXPECT_NEAR(a.pitch_deg, 5.0, 1e-9);
  EXPECT_NEAR(a.heading_deg, 20.0, 1e-9);
  const Attitude mid = attitude_from_dcm(VehicleMotion(m).at(10.0).C_d_n);
  EXPECT_NEAR(wrap_deg_180(mid.heading_deg - 5.0), 0.0, 1e-9);  // 350 -> 20 through 0
}

TEST(SimRig, IntervalMeanMatchesFineQuadrature) {
  const motor::Sequencer seq(motor::RotaryScheme::paper16());
  expect_means_match_fine_quadrature(
      SimRig(RigSettings{}, VehicleMotion(VehicleMotionSettings{}), table_following(seq)));
}

TEST(SimRig, IntervalMeanMatchesFineQuadratureWithTranslationAndLeverArms) {
  VehicleMotionSettings m;
  m.initial.heading_deg = 10.0;
  m.accel_waypoints = {{0.0, Vec3::Zero()}, {3.0, Vec3(0.1, 0.4, 0.0)}, {9.0, Vec3::Zero()}};
  SeaWave heave, roll;
  heave.period_s = 5.0;
  heave.amplitude_si[kSeaHeave] = 1.0;
  roll.period_s = 7.0;
  roll.amplitude_si[kSeaRoll] = 0.05;
  m.sea = {heave, roll};
  RigSettings r;
  r.table_offset_d_m = Vec3(0.2, 1.0, 0.0);
  r.imu_offset_b_m = Vec3(0.05, 0.05, -0.05);
  const motor::Sequencer seq(motor::RotaryScheme::paper16());
  expect_means_match_fine_quadrature(SimRig(r, VehicleMotion(m), table_following(seq)));
}

// A table that turns about the outer axis at a constant rate and stops at
// once at t_stop (an injected stall), on a vehicle at rest with the Earth
// not turning: the mean rate over an interval across the stop is the rate
// times the share of the interval before it, in closed form. The plain rule
// is off there (a rate step is not a polynomial); split at the kink, it is
// exact.
TEST(SimRig, AnIntervalAcrossATableStopIsIntegratedOnEachSide) {
  constexpr double kRate = 80.0 * kDegToRad, kStop = 1.0037;  // rad/s, s
  const TableMotion stopping = [=](double t) {
    motor::GimbalState g;
    g.angles.outer_z_rad = kRate * std::min(t, kStop);
    g.outer_z_rate_rad_s = t < kStop ? kRate : 0.0;
    return g;
  };
  VehicleMotionSettings m;  // static, level
  RigSettings r;
  r.latitude_deg = 0.0;
  const SimRig rig(r, VehicleMotion(m), stopping);
  const double w_ie = 7.2921151467e-5;  // rad/s, the Earth's, north at the equator: in b it turns with the table
  const double t0 = 1.0, t1 = 1.005;
  const IdealImu split = rig.ideal_imu(t0, t1, kStop);
  const double expected_z = kRate * (kStop - t0) / (t1 - t0);
  EXPECT_NEAR(split.gyro_rad_s.z(), expected_z, 1e-12);
  EXPECT_LT(split.gyro_rad_s.head<2>().norm(), 1.01 * w_ie);  // only the Earth's, across
  const IdealImu plain = rig.ideal_imu(t0, t1);
  EXPECT_GT(std::abs(plain.gyro_rad_s.z() - expected_z), 0.01 * kRate) << "the rule across the step (1.8 %)";
  // A kink outside the interval, or none, leaves the rule as it is.
  const IdealImu outside = rig.ideal_imu(t0, t1, 0.5);
  EXPECT_EQ(outside.gyro_rad_s, plain.gyro_rad_s);
}
