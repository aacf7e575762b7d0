#include "sensors/error_model.hpp"

#include <cmath>

namespace rotahrs::sensors {

TriadErrorModel::TriadErrorModel(const TriadErrorSettings& settings, std::uint64_t seed)
    : s_(settings), rng_(seed), has_dK_(!settings.dK.isZero(0.0)) {
  // Start the drift in its steady state so that statistics do not depend on
  // the run length.
  if (s_.drift_sigma > 0.0) {
    for (int i = 0; i < 3; ++i) drift_[i] = s_.drift_sigma * normal_(rng_);
  }
}

Vec3 TriadErrorModel::apply(const Vec3& truth, double dt_s) {
  Vec3 out = truth + s_.bias;
  if (has_dK_) out.noalias() += s_.dK * truth;
  if (s_.sf_noise_half_width > 0.0) {
    for (int i = 0; i < 3; ++i) out[i] += s_.sf_noise_half_width * uniform_(rng_) * truth[i];
  }
  if (s_.drift_sigma > 0.0) {
    if (dt_s != gm_dt_s_) {
      gm_dt_s_ = dt_s;
      gm_phi_ = std::exp(-dt_s / s_.drift_tau_s);
      gm_q_ = s_.drift_sigma * std::sqrt(1.0 - gm_phi_ * gm_phi_);
    }
    for (int i = 0; i < 3; ++i) drift_[i] = gm_phi_ * drift_[i] + gm_q_ * normal_(rng_);
    out += drift_;
  }
  if (s_.noise_density > 0.0) {
    const double sd = s_.noise_density / std::sqrt(dt_s);
    for (int i = 0; i < 3; ++i) out[i] += sd * normal_(rng_);
  }
  return out;
}

double quantise_angle_rad(double angle_rad, double resolution_deg) {
  if (resolution_deg <= 0.0) return angle_rad;
  const double q = resolution_deg * kDegToRad;
  return std::round(angle_rad / q) * q;
}

TableAngles quantise_table(const TableAngles& a, double resolution_deg) {
  return {quantise_angle_rad(a.outer_z_rad, resolution_deg), quantise_angle_rad(a.inner_y_rad, resolution_deg)};
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace rotahrs::sensors
