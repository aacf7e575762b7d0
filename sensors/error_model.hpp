#pragma once
// Inertial sensor error model (docs/design.md sec. 6), one triad:
//   out = (I + dK) truth + bias + drift + white noise + scale-factor noise
// Units are the triad's own: rad/s for a gyro, m/s^2 for an accelerometer.
// Seeded and reproducible: the same seed gives the same error sequence.
#include <cstdint>

#include <boost/random/mersenne_twister.hpp>
#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include "core/frames.hpp"

namespace rotahrs::sensors {

struct TriadErrorSettings {
  Vec3 bias = Vec3::Zero();          // constant bias (unit)
  Mat3 dK = Mat3::Zero();            // diagonal: scale factor error (-); off-diagonal: misalignment (rad).
                                     // dK(i,j) is the response of sensor i to input about axis j.
  double drift_sigma = 0.0;          // first-order Gauss-Markov drift, steady-state sigma (unit)
  double drift_tau_s = 79.577;       // its correlation time (s); 1/(2 pi 0.002 Hz)
  double noise_density = 0.0;        // white noise density (unit/sqrt(Hz)); per-sample std = N/sqrt(dt)
  double sf_noise_half_width = 0.0;  // per-sample scale-factor noise, uniform within +-this (-)
};

class TriadErrorModel {
 public:
  TriadErrorModel(const TriadErrorSettings& settings, std::uint64_t seed);
  // Corrupts one sample of duration dt_s. No allocation.
  Vec3 apply(const Vec3& truth, double dt_s);
  const Vec3& drift() const { return drift_; }

 private:
  TriadErrorSettings s_;
  boost::random::mt19937_64 rng_;
  boost::random::normal_distribution<double> normal_{0.0, 1.0};
  boost::random::uniform_real_distribution<double> uniform_{-1.0, 1.0};
  Vec3 drift_ = Vec3::Zero();
  double gm_dt_s_ = -1.0;  // dt the Gauss-Markov coefficients were made for
  double gm_phi_ = 0.0, gm_q_ = 0.0;
  bool has_dK_ = false;
};

// Encoder: quantised gimbal angle, optionally latched late.
struct EncoderSettings {
  double resolution_deg = 0.03;  // quantisation step, deg; 0 = ideal
  double delay_s = 0.0;          // the reported angle is the one at t - delay_s
};
double quantise_angle_rad(double angle_rad, double resolution_deg);
// Both gimbals as the encoders report them.
TableAngles quantise_table(const TableAngles& angles, double resolution_deg);

// Independent streams for one run from one seed (SplitMix64 finaliser).
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream);

}  // namespace rotahrs::sensors
