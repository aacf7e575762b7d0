#pragma once
// Error-state (multiplicative) Kalman filter on top of the strapdown, with
// the accelerometers as a gravity reference (docs/estimator.md).
//
// The strapdown keeps the nominal IMU attitude q_b_n; this filter keeps the
// gyro and accelerometer error estimates and the covariance of the error
// state
//   x = [phi (3, n frame, rad), d_bg (3, b frame, rad/s), d_ba (3, b frame, m/s^2),
//        d_K (9, gyro scale factor and misalignment, row-major, -),
//        phi_c (3, n frame, rad: phi cloned when the vehicle rested with the table still),
//        w_c (3, n frame, rad/s: the vehicle's creep while it rests, a nuisance),
//        v (1, m/s: the vehicle's speed along its forward axis, for the
//           centripetal acceleration of its turns)]
// with C_b_n(true) = (I + [phi x]) C_b_n(estimate) and the gyro model
// w_measured = (I + K) w + b_g + noise. Gravity is measured once
// per window of update_interval_s: the accelerometer residuals are averaged
// over the window, so the cost per IMU sample is a few additions and the
// 9x9 algebra runs at the window rate. The table is the rate reference:
// over a turn between two dwells at which the vehicle rested, the vehicle's
// attitude must not change, and what the gyro made of the turn measures K
// (docs/estimator.md sec. 4.6).
//
// Pure computation, no allocation after construction.
#include <cstdint>

#include <Eigen/Core>

#include "core/frames.hpp"

namespace rotahrs {

// Which estimator runs on top of the strapdown.
enum class FilterKind : std::uint8_t {
  kPaper,  // strapdown and levelling only (Kang et al. 2014), configured 1-sigma budget
  kEkf,    // this filter: gravity aiding, bias estimation, 1-sigma from its covariance
};
constexpr const char* to_string(FilterKind f) { return f == FilterKind::kEkf ? "ekf" : "paper"; }
constexpr std::uint8_t enum_count(FilterKind) { return 2; }  // values, for decoders

struct EkfSettings {
  // --- process noise: the sensor specification (docs/estimator.md sec. 3) ---
  double gyro_bias_drift_rad_s = 7.27e-5;  // gyro bias instability (Gauss-Markov sigma), rad/s (15 deg/h)
  double gyro_bias_tau_s = 79.6;           // its correlation time, s: random walk 2 sigma^2 / tau
  double accel_bias_walk_m_s2_rts = 1e-5;  // accelerometer bias random walk, m/s^2/sqrt(s)
  // Gyro scale factor and misalignment K, 1-sigma before any data: the
  // diagonal (scale factor, -; 2000 ppm) and the off-diagonal entries
  // (misalignment, rad; 0.6 deg). A datasheet gives them apart, and an
  // unobservable entry keeps its prior, which then bounds its error.
  double scale_factor_sigma = 2e-3;
  double misalignment_sigma_rad = 0.0105;
  // ... left after a fit of the table gyro calibration is removed (the
  // filter's K restarts from zero with this at each fit), -. As large as
  // the uncalibrated figure by default: a fit made while the vehicle moved
  // can be off by as much.
  double scale_misalignment_sigma_calibrated = 2e-3;
  // --- gravity measurement (docs/estimator.md sec. 4) ---
  double update_interval_s = 0.1;  // accelerometer residuals averaged this long per update, s
  double accel_floor_m_s2 =
      0.01;  // 1-sigma of specific force that is not gravity at rest (vibration, lever arms), m/s^2
  // | mean |f| - g | beyond this: the vehicle accelerates, no update, m/s^2.
  double norm_gate_m_s2 = 0.2;
  // Under dynamics the noise grows: R += (norm_noise_gain x | |f| - g |)^2, -.
  double norm_noise_gain = 3.0;
  // The vehicle's forward speed, a state: a turn at rate w accelerates it
  // by w x v, which the accelerometers see as tilt. Its 1-sigma before any
  // turn and its Gauss-Markov time constant (a speed learnt in one turn
  // is kept for the next), m/s, s.
  double turn_speed_m_s = 1.5;
  double turn_speed_tau_s = 300.0;
  // Acceleration the innovations show beyond what the covariance explains
  // is taken as vehicle dynamics and added to R; it rises at once and
  // decays with this time constant (half a long wave period), s.
  double dynamics_tau_s = 6.0;
  double chi2_gate = 16.27;  // innovation test, 3 degrees of freedom (99.9 %), -
  // --- initial uncertainty ---
  double given_sigma_deg = 0.01;  // attitude given from outside (calibrated turntable, simulator truth), deg
  // Tilt levelled on the table is taken as no better than this: the
  // levelling model knows only the accelerometers' noise and bias, not the
  // encoders' quantisation and timing nor the gyro noise of the first
  // samples, and a filter started at 0 stays overconfident (the fault
  // matrix, tests/daemon/test_fault_matrix.cpp), deg.
  double levelled_sigma_min_deg = 0.1;
  // --- the table as a rate reference (docs/estimator.md sec. 4.6) ---
  // A dwell this long at rest opens or closes a measurement over the
  // table's turns in between, s; 0: no rate reference. The paper's scheme
  // has no dwell, but its raised-cosine steps turn slower than the rate
  // below for 0.54 s at each step's end.
  double rate_ref_min_dwell_s = 0.3;
  // The table dwells while both gimbals turn slower than this (encoders), deg/s.
  double rate_ref_table_still_deg_s = 0.5;
  // The vehicle rests when its attitude turned less than this rate over the
  // dwell (beyond 3 sigma of the gyro's angle random walk), deg/s.
  double rate_ref_rest_gate_deg_s = 0.05;
  // A resting vehicle still creeps (a moored one swings slowly in yaw, far
  // below what a dwell can see): the creep is a state, 1-sigma at the first
  // rest (deg/s) and a random walk from there (deg/s/sqrt(s)). It is common
  // to turns of both senses, the scale factor's effect is not.
  double rate_ref_creep_sigma_deg_s = 0.1;
  double rate_ref_creep_walk_deg_s_rts = 0.003;
};
template <FieldsOf<EkfSettings> T, typename F>
void for_each_field(T& s, F&& f) {
  auto& [gyro_bias_drift_rad_s, gyro_bias_tau_s, accel_bias_walk_m_s2_rts, scale_factor_sigma, misalignment_sigma_rad,
         scale_misalignment_sigma_calibrated, update_interval_s, accel_floor_m_s2, norm_gate_m_s2, norm_noise_gain,
         turn_speed_m_s, turn_speed_tau_s, dynamics_tau_s, chi2_gate, given_sigma_deg, levelled_sigma_min_deg,
         rate_ref_min_dwell_s, rate_ref_table_still_deg_s, rate_ref_rest_gate_deg_s, rate_ref_creep_sigma_deg_s,
         rate_ref_creep_walk_deg_s_rts] = s;
  f("gyro_bias_drift_rad_s", gyro_bias_drift_rad_s), f("gyro_bias_tau_s", gyro_bias_tau_s);
  f("accel_bias_walk_m_s2_rts", accel_bias_walk_m_s2_rts), f("scale_factor_sigma", scale_factor_sigma);
  f("misalignment_sigma_rad", misalignment_sigma_rad);
  f("scale_misalignment_sigma_calibrated", scale_misalignment_sigma_calibrated);
  f("update_interval_s", update_interval_s);
  f("accel_floor_m_s2", accel_floor_m_s2), f("norm_gate_m_s2", norm_gate_m_s2);
  f("norm_noise_gain", norm_noise_gain), f("turn_speed_m_s", turn_speed_m_s);
  f("turn_speed_tau_s", turn_speed_tau_s), f("dynamics_tau_s", dynamics_tau_s);
  f("chi2_gate", chi2_gate);
  f("given_sigma_deg", given_sigma_deg), f("levelled_sigma_min_deg", levelled_sigma_min_deg);
  f("rate_ref_min_dwell_s", rate_ref_min_dwell_s), f("rate_ref_table_still_deg_s", rate_ref_table_still_deg_s);
  f("rate_ref_rest_gate_deg_s", rate_ref_rest_gate_deg_s);
  f("rate_ref_creep_sigma_deg_s", rate_ref_creep_sigma_deg_s);
  f("rate_ref_creep_walk_deg_s_rts", rate_ref_creep_walk_deg_s_rts);
}

// The sensor figures the filter shares with the rest of the navigator.
struct EkfSensorSpec {
  double gyro_noise_rad_s_rthz = 1.57e-4;  // angle random walk, rad/s/sqrt(Hz)
  double gyro_bias_rad_s = 7.27e-5;        // initial gyro bias 1-sigma, rad/s
  double accel_noise_m_s2_rthz = 0.0;      // accelerometer white noise, m/s^2/sqrt(Hz)
  double accel_bias_m_s2 = 0.049;          // initial accelerometer bias 1-sigma, m/s^2
  double gravity_m_s2 = 9.80665;
  double latitude_deg = 30.0;
  double encoder_resolution_rad = 0.0;  // one encoder count, rad
};

// What the last window's gravity update did.
enum class GravityVerdict : std::uint8_t { kNone, kUsed, kRejectedNorm, kRejectedChi2, kFilterReset };
// What the window's rate-reference measurement did.
enum class RateRefVerdict : std::uint8_t { kNone, kUsed, kRejectedChi2 };
struct EkfVerdict {
  GravityVerdict gravity = GravityVerdict::kNone;
  RateRefVerdict rate_ref = RateRefVerdict::kNone;
};

class AttitudeEkf {
 public:
  static constexpr int kStates = 25;
  using MatN = Eigen::Matrix<double, kStates, kStates>;
  using VecN = Eigen::Matrix<double, kStates, 1>;

  AttitudeEkf(const EkfSettings& settings, const EkfSensorSpec& spec);

  // Attitude known to these 1-sigmas (tilt per axis, heading), rad; the bias
  // estimates and their uncertainty are kept, their correlation with the old
  // attitude dropped. The first start sets the biases to zero with the
  // specification's 1-sigma.
  void start(double tilt_sigma_rad, double heading_sigma_rad);
  // The levelling measured the accelerometer bias (b frame, m/s^2) to this
  // 1-sigma: taken where it knows better than the filter does, with its
  // correlations dropped. Without it the filter starts at zero and, until a
  // turn separates bias from tilt, pulls the tilt by the bias's share.
  void seed_accel_bias(const Vec3& bias_m_s2, double sigma_m_s2);
  // Adds variance to the attitude (what a bridged gap may have hidden), rad.
  void inflate_attitude(double sigma_rad);
  void set_heading_sigma(double sigma_rad);

  // w = (I + K)^-1 (w_measured - b_g): exactly, since K^2 w (1e-4 of the
  // table's rate) is as large as the bias the filter resolves.
  Vec3 corrected_gyro(const Vec3& gyro_rad_s) const { return I_plus_K_inv_ * (gyro_rad_s - gyro_bias_rad_s_); }
  // The table gyro calibration removed a new fit: K restarts from zero with
  // the calibrated 1-sigma.
  void restart_scale_misalignment(bool calibrated);
  // One IMU sample, after the strapdown has integrated it: C_b_n is the
  // attitude at the sample's end, gyro_rad_s the corrected rate.
  void accumulate(const Mat3& C_b_n, const Vec3& gyro_rad_s, const Vec3& accel_m_s2, double dt_s);
  bool window_full() const { return window_s_ >= settings_.update_interval_s - 1e-9; }
  // Propagates the covariance over the window and applies the gravity
  // measurement; phi_n_rad receives the attitude correction to apply to the
  // strapdown, C_b_n <- (I + [phi x]) C_b_n (zero when nothing was applied).
  // turn_x_forward_n_rad_s: the vehicle's own mean rate over the window (n)
  // times its forward axis (n), the centripetal acceleration per m/s of
  // forward speed.
  // table_rotating: K is learnt only while the table turns the IMU through
  // its scheme; without, K is a consider state (its uncertainty still
  // counts, its estimate is not moved by the vehicle's own ambiguous motion).
  // rate_ref_C_d_n: the vehicle attitude now, at rest with the table still
  // after it turned since the clone; the vehicle did not turn in between
  // (docs/estimator.md sec. 4.6). Null: no such measurement this window.
  EkfVerdict update(const Vec3& turn_x_forward_n_rad_s, bool table_rotating, const Mat3* rate_ref_C_d_n,
                    Vec3& phi_n_rad);

  // The vehicle rests with the table still: its attitude C_d_n now and the
  // error phi are cloned, the start of a rate-reference measurement. The
  // first rest after a break starts the creep from its prior.
  void clone_attitude(const Mat3& C_d_n);
  // Nothing ties the attitude now to the clone's any more (a gap, a new
  // heading, the vehicle moved, a refused measurement).
  void drop_clone();
  bool clone_valid() const { return clone_valid_; }

  const Vec3& gyro_bias_rad_s() const { return gyro_bias_rad_s_; }
  const Vec3& accel_bias_m_s2() const { return accel_bias_m_s2_; }
  const Mat3& scale_misalignment() const { return K_; }
  double forward_speed_m_s() const { return speed_m_s_; }
  const MatN& covariance() const { return P_; }
  // 1-sigma of (pitch, roll, heading) of a vehicle attitude C_d_n whose
  // error is the filter's phi (the table angles are measured), rad.
  Vec3 euler_sigma_rad(const Mat3& C_d_n) const;
  std::uint64_t resets() const { return resets_; }
  // Vehicle acceleration the innovations show (1-sigma added to R), m/s^2.
  double dynamics_m_s2() const { return std::sqrt(dynamics_var_); }

 private:
  void clear_window();
  void set_scale_misalignment_prior(double scale_sigma, double misalignment_sigma_rad);
  void reset_covariance();
  // The measurements of a window (z = H x + v, v ~ N(0, r I)), each on top
  // of the corrections dx already made; K's gain rows zeroed unless
  // learn_K. Non-finite algebra sets finite_ false.
  using Mat3N = Eigen::Matrix<double, 3, kStates>;
  GravityVerdict gravity_update(const Vec3& turn_x_forward_n_rad_s, bool table_rotating, double T, VecN& dx);
  RateRefVerdict rate_ref_update(const Mat3& C_d_n, VecN& dx);
  // z^T S^-1 z with S = H P H^T + r I; NaN when S is not positive definite.
  static double chi2(const Mat3& HPHt, double r, const Vec3& innovation);
  void joseph_update(const Mat3N& H, const Vec3& z, double r, bool learn_K, VecN& dx);

  EkfSettings settings_;
  EkfSensorSpec spec_;
  Vec3 w_ie_n_rad_s_;
  Vec3 gyro_bias_rad_s_ = Vec3::Zero();
  Vec3 accel_bias_m_s2_ = Vec3::Zero();
  Mat3 K_ = Mat3::Zero();
  Mat3 I_plus_K_inv_ = Mat3::Identity();  // (I + K)^-1, renewed with K
  double speed_m_s_ = 0.0;                // forward speed estimate, m/s
  MatN P_ = MatN::Zero();
  bool started_ = false;
  double dynamics_var_ = 0.0;  // detected vehicle acceleration variance, (m/s^2)^2
  std::uint64_t resets_ = 0;
  bool finite_ = true;  // the last update's algebra stayed finite

  // The rate reference: the vehicle attitude at the clone, the time since
  // (s), and the creep estimate (n frame, rad/s).
  bool clone_valid_ = false;
  Mat3 clone_C_d_n_ = Mat3::Identity();
  double clone_age_s_ = 0.0;
  Vec3 creep_rad_s_ = Vec3::Zero();

  // The window being accumulated.
  double window_s_ = 0.0;
  Mat3 sum_C_n_b_dt_ = Mat3::Zero();  // integral of C_n_b: the measurement's attitude column block
  Mat3 sum_C_b_n_dt_ = Mat3::Zero();  // integral of C_b_n: phi's response to a gyro bias error
  Eigen::Matrix<double, 3, 9> sum_C_b_n_W_dt_ = Eigen::Matrix<double, 3, 9>::Zero();  // ... to a K error
  Vec3 sum_residual_dt_ = Vec3::Zero();                                               // integral of f - b_a - C_n_b g
  double sum_norm_dt_ = 0.0;                                                          // integral of |f - b_a|
};

}  // namespace rotahrs
