// Installation calibration and levelling against closed-form data.
#include <gtest/gtest.h>

#include "estimator/alignment.hpp"
#include "estimator/calibration.hpp"

using namespace rotahrs;

namespace {

constexpr double kG = 9.80665;

// Exact dwells for a level vehicle: f_b = C_r_b C_d_r [0, 0, g] + bias.
std::array<CalibrationDwell, 4> exact_dwells(const Mat3& C_b_r, const Vec3& bias) {
  std::array<CalibrationDwell, 4> d;
  const auto dirs = calibration_directions();
  for (int i = 0; i < 4; ++i) {
    d[i].table = d[i].commanded = dirs[i];
    d[i].mean_accel_m_s2 = C_b_r.transpose() * C_r_d(dirs[i]).transpose() * Vec3(0, 0, kG) + bias;
    d[i].mean_gyro_rad_s = Vec3(0, 5e-5, 3e-5);
    d[i].accel_std_m_s2 = 0.005;
    d[i].averaged_s = 10.0;
  }
  return d;
}

double angle_deg(const Mat3& a, const Mat3& b) { return Eigen::AngleAxisd(a * b.transpose()).angle() * kRadToDeg; }

std::string error_of(const std::array<CalibrationDwell, 4>& d, InstallCalibrationSettings s = {}) {
  try {
    calibrate_installation(d, s);
  } catch (const CalibrationError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(InstallCalibration, ExactDataGivesTheExactDcmAndBias) {
  for (const Vec3& e : {Vec3(1, 1, 1), Vec3(-2, 0.5, 3), Vec3(0.2, -1.5, -0.7)}) {
    const Mat3 C_b_r = dcm_from_euler({e.x() * kDegToRad, e.y() * kDegToRad, e.z() * kDegToRad});
    const Vec3 bias(0.049, -0.03, 0.02);  // ~5 mg
    const InstallCalibrationResult r = calibrate_installation(exact_dwells(C_b_r, bias));
    EXPECT_LT(angle_deg(r.C_b_r, C_b_r), 1e-9);
    EXPECT_LT((r.accel_bias_m_s2 - bias).norm(), 1e-12);
    EXPECT_TRUE(r.good) << r.verdict;
    for (double res : r.residual_deg) EXPECT_LT(res, 1e-9);
  }
}

TEST(InstallCalibration, RefusesBadData) {
  const Mat3 C = dcm_from_euler({0.01, 0.02, -0.01});
  auto d = exact_dwells(C, Vec3::Zero());
  d[1].table.inner_y_rad += 1.0 * kDegToRad;
  EXPECT_NE(error_of(d).find("table not settled"), std::string::npos);

  d = exact_dwells(C, Vec3::Zero());
  d[2].mean_gyro_rad_s = Vec3(0, 0, 1.0 * kDegToRad);
  EXPECT_NE(error_of(d).find("turning"), std::string::npos);

  d = exact_dwells(C, Vec3::Zero());
  d[3].accel_std_m_s2 = 0.5;
  EXPECT_NE(error_of(d).find("vehicle moving"), std::string::npos);

  d = exact_dwells(C, Vec3::Zero());
  d[0].averaged_s = 0.5;
  EXPECT_NE(error_of(d).find("shorter than"), std::string::npos);

  // One direction reads 1 % long: the bias pairs disagree by 0.05 m/s^2.
  d = exact_dwells(C, Vec3::Zero());
  d[1].mean_accel_m_s2 *= 1.01;
  EXPECT_NE(error_of(d).find("inconsistent"), std::string::npos);

  // A 0.3 % scale error on one axis: biases agree, magnitudes do not.
  d = exact_dwells(Mat3::Identity(), Vec3::Zero());
  for (auto& x : d) x.mean_accel_m_s2.z() *= 1.003;
  EXPECT_NE(error_of(d).find("magnitudes differ"), std::string::npos);

  // The IMU never moved although the encoders say it did.
  d = exact_dwells(C, Vec3::Zero());
  for (auto& x : d) x.mean_accel_m_s2 = Vec3(0, 0, kG);
  EXPECT_NE(error_of(d).find("inconsistent"), std::string::npos);

  d = exact_dwells(C, Vec3::Zero());
  std::swap(d[1], d[3]);
  EXPECT_NE(error_of(d).find("was not commanded"), std::string::npos);

  InstallCalibrationSettings strict;
  strict.rank_ratio_min = 1.5;  // no data can pass: the rank test must speak
  EXPECT_NE(error_of(exact_dwells(C, Vec3::Zero()), strict).find("degenerate"), std::string::npos);
}

TEST(InstallCalibration, DwellAveragerMeansAndSpread) {
  DwellAverager a;
  a.add(Vec3(0, 0, 9.0), Vec3(0, 0, 0.1), {0, 1.0}, 0.5);
  a.add(Vec3(0, 0, 11.0), Vec3(0, 0, 0.3), {0, 1.0}, 0.5);
  const CalibrationDwell d = a.finish({0, 1.0});
  EXPECT_DOUBLE_EQ(d.mean_accel_m_s2.z(), 10.0);
  EXPECT_DOUBLE_EQ(d.mean_gyro_rad_s.z(), 0.2);
  EXPECT_NEAR(d.accel_std_m_s2, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(d.averaged_s, 1.0);
}

TEST(Levelling, VehicleFrameMeanGivesVehicleTilt) {
  const Attitude truth{4.0, -7.0, 200.0};
  const Mat3 C_b_r = dcm_from_euler({0.01, -0.02, 0.03});
  Leveller lv(C_b_r);
  for (double y = 0.0; y < 3.0; y += 0.1) {
    const TableAngles t{0.5 * y, y};
    lv.add((dcm_from_attitude(truth) * C_r_d(t) * C_b_r).transpose() * Vec3(0, 0, kG), t, 0.01);
  }
  const LevelEstimate e = lv.estimate();
  EXPECT_NEAR(e.pitch_rad * kRadToDeg, truth.pitch_deg, 1e-9);
  EXPECT_NEAR(e.roll_rad * kRadToDeg, truth.roll_deg, 1e-9);
  const Attitude a = attitude_from_dcm(C_d_n_from_level(e, truth.heading_deg));
  EXPECT_NEAR(a.heading_deg, truth.heading_deg, 1e-9);
}

TEST(Levelling, TheWindowSeparatesTheBiasWhereverTheTableTurned) {
  // Exact samples of a tilted vehicle with a bias fixed in b: where the
  // table turned, the window gives the bias exactly, a whole cycle or not;
  // held still, the bias cannot be told from the tilt and the window says so.
  const Attitude truth{4.0, -7.0, 200.0};
  const Mat3 C_b_r = dcm_from_euler({0.01, -0.02, 0.03});
  const Vec3 bias(5e-3 * kG, -4e-3 * kG, 3e-3 * kG);
  auto sample = [&](const TableAngles& t) {
    return Vec3((dcm_from_attitude(truth) * C_r_d(t) * C_b_r).transpose() * Vec3(0, 0, kG) + bias);
  };
  for (const double turned : {1.0, 0.7, 0.3}) {  // of a cycle: outer once round, inner three times
    SCOPED_TRACE(turned);
    Leveller lv(C_b_r);
    for (double u = 0.0; u < turned; u += 1e-3) {
      const TableAngles t{2.0 * kPi * u, 6.0 * kPi * u};
      lv.add(sample(t), t, 0.01);
    }
    const LevelBias e = lv.accel_bias();
    EXPECT_GT(e.bias_separation, 0.1);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.accel_bias_b_m_s2[i], bias[i], 1e-9) << "axis " << i;
  }
  Leveller held(C_b_r);
  for (int k = 0; k < 100; ++k) held.add(sample({0.3, 0.2}), {0.3, 0.2}, 0.01);
  EXPECT_LT(held.accel_bias().bias_separation, 1e-9);
}

TEST(Levelling, ExpectedAccuracyClosedForms) {
  const LevelAccuracy s = expected_level_accuracy(0.0, 5e-3 * kG, 100.0, false);
  EXPECT_NEAR(s.bias_deg, std::atan(5e-3) * kRadToDeg, 1e-12);  // 0.286 deg
  const LevelAccuracy c = expected_level_accuracy(1e-3, 5e-3 * kG, 100.0, true);
  EXPECT_DOUBLE_EQ(c.bias_deg, 0.0);
  EXPECT_NEAR(c.noise_deg, 1e-3 / (kG * 10.0) * kRadToDeg, 1e-15);
  // 5 s lost of 100 s: the bias over the lost time and over the 5 s run on to
  // make it up, 2 x 5 / 100 of it; never more than the whole bias.
  const LevelAccuracy lost = expected_level_accuracy(0.0, 5e-3 * kG, 100.0, true, 5.0, kG);
  EXPECT_NEAR(lost.bias_deg, std::atan(0.1 * 5e-3) * kRadToDeg, 1e-12);
  EXPECT_NEAR(expected_level_accuracy(0.0, 5e-3 * kG, 100.0, true, 80.0, kG).bias_deg, s.bias_deg, 1e-12);
}
