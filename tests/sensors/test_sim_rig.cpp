// The simulated rig's truth is self-consistent: the rates it reports are the
// derivatives of the attitudes it reports (numerical differentiation), and
// the specific force is gravity seen in the body.
#include <gtest/gtest.h>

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
  const SimRig rig(RigSettings{}, VehicleMotion(VehicleMotionSettings{}), table_following(seq));
  for (double t0 : {0.0, 3.21, 9.99, 100.0}) {
    const double t1 = t0 + 0.01;
    Vec3 fine = Vec3::Zero();
    const int n = 2000;  // midpoint rule, error ~ h^2 w'' / 24
    for (int i = 0; i < n; ++i) fine += rig.at(t0 + (i + 0.5) * (t1 - t0) / n).w_ib_b_rad_s;
    fine /= n;
    EXPECT_LT((rig.ideal_imu(t0, t1).gyro_rad_s - fine).norm(), 1e-10) << t0;
  }
}
