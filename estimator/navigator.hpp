#pragma once
// The navigator: IMU and encoder sample streams in, vehicle attitude records
// out. It validates samples, lines the encoder angles up with each IMU sample
// time, levels the vehicle, then runs the AHRS.
//
// Pure computation: no threads, clocks, files or I/O. The daemon's estimator
// thread, offline replay and the tests feed it the same way, and its only
// notion of time is the samples' own timestamps (CLOCK_MONOTONIC ns).
// No allocation after construction.
#include <array>
#include <cstddef>
#include <cstdint>

#include "estimator/ahrs.hpp"
#include "estimator/alignment.hpp"
#include "core/samples.hpp"

namespace rotahrs {

struct NavigatorSettings {
  // --- sensor ---
  double imu_rate_hz = 200.0;          // nominal IMU sample rate, Hz
  double gyro_range_rad_s = 34.9;      // gyro full scale, rad/s (2000 deg/s)
  double accel_range_m_s2 = 156.9;     // accelerometer full scale, m/s^2 (16 g)
  double saturation_fraction = 0.999;  // |x| >= this * full scale counts as saturated, -
  // --- timing ---
  double encoder_delay_s = 0.0;      // encoder stamps are late by this: the angle stamped t was true at t - delay, s
  double max_encoder_wait_s = 0.02;  // hold an IMU sample at most this long (IMU time) for a later encoder sample, s
  double gap_factor = 2.5;           // an interval above gap_factor / imu_rate_hz is a gap, -
  double clock_jump_tolerance_s = 0.25;  // IMU and encoder clocks disagreeing by more than this is a clock jump, s
  // --- alignment ---
  double level_window_s = 128.0;   // levelling averages this much data, s (one rotation cycle: bias cancels)
  bool level_whole_cycles = true;  // the window spans whole rotation cycles (for the sigma model)
  double heading_deg = 0.0;        // heading from the external heading source, deg compass
  // --- 1-sigma model, per angle ---
  double heading_sigma_deg = 0.5;          // heading source accuracy, deg
  double gyro_noise_rad_s_rthz = 1.57e-4;  // angle random walk N, rad/s/sqrt(Hz) (0.009 deg/s/sqrt(Hz))
  double accel_noise_m_s2_rthz = 0.0;      // accelerometer white noise, m/s^2/sqrt(Hz) (levelling sigma)
  double accel_bias_m_s2 = 0.049;          // accelerometer bias, m/s^2 (5 mg; static levelling sigma)
  double gyro_bias_rad_s = 7.27e-5;        // gyro bias, rad/s (15 deg/h): drift rate without rotation
  double rotation_residual_deg = 2.0;      // bounded error left by scale factor and misalignment with rotation, deg
  AhrsSettings ahrs;                       // latitude, coning, installation DCM C_b_r
};

enum class NavState : std::uint8_t { kWaiting, kAligning, kNavigating };
const char* to_string(NavState s);

// Conditions of the last record, PX4 EKF2 style: one named boolean each.
struct NavFlags {
  bool aligned = false;               // levelling done, attitude valid
  bool rotation_active = true;        // the table runs the scheme (told by the caller)
  bool imu_gap = false;               // this sample followed a gap, bridged with the encoders
  bool clock_jump = false;            // the IMU clock jumped; its offset was re-estimated
  bool encoder_extrapolated = false;  // no encoder sample after this IMU time: angles extrapolated
  bool sample_rejected = false;       // the last input sample was rejected
};

struct NavCounters {
  std::uint64_t imu_accepted = 0;
  std::uint64_t rejected_nonfinite = 0;      // NaN or inf
  std::uint64_t rejected_out_of_range = 0;   // beyond full scale: corrupt
  std::uint64_t rejected_saturated = 0;      // at full scale: true value unknown
  std::uint64_t rejected_non_monotonic = 0;  // timestamp not after the previous one
  std::uint64_t gaps = 0;                    // gaps bridged
  std::uint64_t clock_jumps = 0;
  std::uint64_t encoder_extrapolated = 0;
  std::uint64_t encoder_rejected = 0;  // non-finite or non-monotonic encoder samples
  std::uint64_t pending_overflow = 0;  // IMU samples processed early because the hold queue was full
  std::uint64_t rejected() const {
    return rejected_nonfinite + rejected_out_of_range + rejected_saturated + rejected_non_monotonic;
  }
};

// One output record: fixed size, trivially copyable (rings, shared memory).
struct NavOutput {
  std::int64_t t_ns = 0;                    // IMU sample time, CLOCK_MONOTONIC ns (IMU clock offset removed)
  std::array<double, 4> q_d_n{1, 0, 0, 0};  // vehicle attitude quaternion d -> n, (w, x, y, z)
  double pitch_deg = 0.0, roll_deg = 0.0, heading_deg = 0.0;
  std::array<double, 3> sigma_deg{};     // 1-sigma estimate: pitch, roll, heading, deg
  std::array<double, 3> w_nd_d_rad_s{};  // vehicle angular rate (Earth rate removed) in d, rad/s
  std::array<double, 3> f_d_m_s2{};      // specific force in d, m/s^2
  std::array<double, 3> gyro_b_rad_s{};  // the IMU sample as measured, b frame, rad/s
  std::array<double, 3> accel_b_m_s2{};  // the IMU sample as measured, b frame, m/s^2
  TableAngles table;                     // encoder angles at the IMU time, rad
  NavState state = NavState::kWaiting;
  NavFlags flags;
  NavCounters counters;
};

// Why a sample was rejected (kNone: accepted).
enum class SampleFault : std::uint8_t { kNone, kNonFinite, kOutOfRange, kSaturated, kNonMonotonic };
// Validation alone, so that a source can count faults where they happen.
SampleFault check_imu_sample(const ImuSample& s, const NavigatorSettings& settings);

class Navigator {
 public:
  explicit Navigator(const NavigatorSettings& settings);

  // Starts over: levelling again, counters kept.
  void restart_alignment();
  // Whether the table runs the rotary scheme (it stops on a stall): changes
  // the error model only, the integration is the same.
  void set_rotation_active(bool active);
  // A heading from outside (command): while aligning it becomes the initial
  // heading; while navigating the vehicle attitude is re-headed at once,
  // pitch and roll kept.
  void set_heading(double heading_deg);
  // A new installation calibration C_b_r: the IMU attitude is kept, so the
  // vehicle attitude takes the corrected installation from the next record.
  void set_installation(const Mat3& C_b_r);

  void add_encoder(const EncoderSample& s);
  // Queues an IMU sample (rejected ones are counted and dropped). Returns false if rejected.
  bool add_imu(const ImuSample& s);
  // Processes the oldest queued IMU sample whose encoder angles are known
  // (or waited for long enough); true when `out` was written.
  bool next(NavOutput& out);

  NavState state() const { return state_; }
  const NavCounters& counters() const { return counters_; }
  const NavFlags& flags() const { return flags_; }
  const NavigatorSettings& settings() const { return s_; }

 private:
  static constexpr std::size_t kEncoderHistory = 64;
  static constexpr std::size_t kPending = 64;

  struct Pending {
    ImuSample sample;         // time corrected for clock jumps
    bool after_gap = false;   // samples were lost before this one
    bool after_jump = false;  // the IMU clock jumped before this one
  };
  struct Lookup {
    TableAngles angles;
    Vec3 rates_rad_s = Vec3::Zero();  // (outer z, inner y, unused)
    bool extrapolated = false;
  };
  // Encoder angles true at IMU time t_ns (delay applied).
  Lookup table_at(std::int64_t t_ns) const;
  const EncoderSample& encoder(std::size_t age) const;  // 0 = newest
  void process(const Pending& p, NavOutput& out);
  // mean_table: table rates over the sample interval, angle at its middle.
  void fill_output(const ImuSample& s, const Lookup& table, const Lookup& mean_table, NavOutput& out) const;
  std::array<double, 3> sigma_deg(double t_s) const;

  NavigatorSettings s_;
  Ahrs ahrs_;
  Leveller leveller_;
  Vec3 w_ie_n_rad_s_;
  NavState state_ = NavState::kWaiting;
  NavFlags flags_;
  NavCounters counters_;
  std::int64_t nominal_dt_ns_;

  std::array<EncoderSample, kEncoderHistory> enc_{};
  std::size_t enc_count_ = 0, enc_head_ = 0;  // head: next write

  std::array<Pending, kPending> pending_{};
  std::size_t pending_count_ = 0, pending_head_ = 0;  // head: oldest

  std::int64_t last_imu_t_ns_ = 0;    // last accepted (corrected) IMU time
  std::int64_t newest_imu_t_ns_ = 0;  // newest queued (corrected) IMU time
  bool have_imu_ = false;
  std::int64_t imu_clock_offset_ns_ = 0;  // subtracted from IMU stamps after a clock jump
  std::int64_t aligned_t_ns_ = 0;
  std::int64_t rotation_stopped_t_ns_ = -1;  // when rotation stopped, -1 while rotating
  TableAngles last_table_;                   // table angles at the last accepted IMU time
  double level_sigma_deg_ = 0.0;
};

}  // namespace rotahrs
