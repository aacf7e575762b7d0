#include "motor/scheme_analysis.hpp"

#include <stdexcept>

#include "motor/kinematics.hpp"

namespace rotahrs::motor {
namespace {

// Integrates phi_dot = -C_r_d(t) (b + dK w_b(t)) step by step with Simpson's
// rule, nodes on the step boundaries (the profile's jerk jumps there).
// Each Simpson panel is two intervals; phi is recorded at panel ends.
ErrorTrajectory integrate(const RotaryScheme& scheme, const Vec3& b, const Mat3& dK, int n, Mat3* integral_C) {
  if (n < 2 || n % 2 != 0) throw std::invalid_argument("intervals_per_step must be even and >= 2");
  const Sequencer seq(scheme);
  auto rate_n = [&](double t, Mat3& C) {
    const GimbalState g = seq.at(t);
    C = C_r_d(g.angles);
    return Vec3(-C * (b + dK * table_body_rate_rad_s(g, Mat3::Identity())));
  };
  ErrorTrajectory tr;
  Vec3 phi = Vec3::Zero();
  Mat3 sumC = Mat3::Zero();
  tr.t_s.push_back(0.0);
  tr.phi_n_rad.push_back(phi);
  double t0 = 0.0;
  for (const auto& st : scheme.steps) {
    for (const double span : {st.duration_s, st.dwell_s}) {
      if (span <= 0.0) continue;
      const double h = span / n;
      for (int k = 0; k < n; k += 2) {
        Mat3 Ca, Cb, Cc;
        const double ta = t0 + k * h;
        const Vec3 fa = rate_n(ta, Ca), fb = rate_n(ta + h, Cb), fc = rate_n(ta + 2 * h, Cc);
        phi += (h / 3.0) * (fa + 4.0 * fb + fc);
        sumC += (h / 3.0) * (Ca + 4.0 * Cb + Cc);
        tr.t_s.push_back(ta + 2 * h);
        tr.phi_n_rad.push_back(phi);
      }
      t0 += span;
    }
  }
  if (integral_C) *integral_C = sumC;
  return tr;
}

ErrorResponse summarise(std::string source, const ErrorTrajectory& tr, double unit_to_deg) {
  ErrorResponse r{std::move(source), Vec3::Zero(), tr.phi_n_rad.back() * unit_to_deg};
  for (const Vec3& p : tr.phi_n_rad) r.peak_abs = r.peak_abs.cwiseMax(p.cwiseAbs() * unit_to_deg);
  return r;
}

}  // namespace

ErrorTrajectory propagate_first_order(const RotaryScheme& scheme, const Vec3& bias_rad_s, const Mat3& dK,
                                      int intervals_per_step) {
  return integrate(scheme, bias_rad_s, dK, intervals_per_step, nullptr);
}

SchemeAnalysis analyse_scheme(const RotaryScheme& scheme, int n) {
  SchemeAnalysis a;
  a.cycle_s = scheme.cycle_s();
  const char* axis = "xyz";
  integrate(scheme, Vec3::Zero(), Mat3::Zero(), n, &a.integral_C_r_d_s);
  for (int j = 0; j < 3; ++j) {
    const Vec3 b = Vec3::Unit(j) * kDegPerHourToRadPerSec;  // 1 deg/h
    a.bias.push_back(
        summarise(std::string("bias ") + axis[j], integrate(scheme, b, Mat3::Zero(), n, nullptr), kRadToDeg));
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Mat3 dK = Mat3::Zero();
      dK(i, j) = 1e-3;
      a.dK.push_back(summarise(std::string("dK[") + axis[i] + "][" + axis[j] + "]",
                               integrate(scheme, Vec3::Zero(), dK, n, nullptr), kRadToDeg));
    }
  }
  return a;
}

}  // namespace rotahrs::motor
