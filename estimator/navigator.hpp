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
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "core/samples.hpp"
#include "estimator/ahrs.hpp"
#include "estimator/alignment.hpp"
#include "estimator/attitude_ekf.hpp"
#include "estimator/gyrocompass.hpp"
#include "estimator/table_gyro_cal.hpp"

namespace rotahrs {

// How the navigator starts its attitude.
enum class InitialAttitude : std::uint8_t {
  kLevel,  // level the vehicle over level_window_s (at rest), heading from heading_deg
  kGiven,  // given_attitude at the start of the first sample (the paper's calibrated turntable; simulator truth)
};
const char* to_string(InitialAttitude a);
constexpr std::uint8_t enum_count(InitialAttitude) { return 2; }  // values, for decoders

// Where a levelled start takes its heading from.
enum class InitialHeading : std::uint8_t {
  kGiven,        // heading_deg (config, command), known or not as heading_known says
  kGyrocompass,  // north from the Earth rate while levelling (estimator/gyrocompass.hpp, docs/estimator.md sec. 8)
};
const char* to_string(InitialHeading h);
constexpr std::uint8_t enum_count(InitialHeading) { return 2; }  // values, for decoders

struct NavigatorSettings {
  // --- sensor ---
  double imu_rate_hz = 200.0;          // nominal IMU sample rate, Hz
  double gyro_range_rad_s = 34.9;      // gyro full scale, rad/s (2000 deg/s)
  double accel_range_m_s2 = 156.9;     // accelerometer full scale, m/s^2 (16 g)
  double saturation_fraction = 0.999;  // |x| >= this * full scale counts as saturated, -
  // --- timing ---
  double encoder_delay_s = 0.0;  // encoder stamps are late by this: the angle stamped t was true at t - delay, s
  // One encoder count: the table angles, and so the vehicle attitude, are
  // known to about this. The filter's 1-sigma adds it in quadrature: its
  // covariance is the IMU attitude's, which the encoders do not enter (the
  // fault matrix with 0.03 deg encoders found records 3.6 sigma off), deg.
  double encoder_resolution_deg = 0.0;
  // The table's top angular acceleration (its scheme's steps, its moves).
  // A straight line between encoder samples h apart is off by at most a
  // u (h - u) / 2 at u from one end: the 1-sigma carries it; levelling and
  // the table calibration leave out samples off by more than a count, such
  // as those inside a hole the motor thread left under load, and the
  // gyrocompass chains across them (docs/design.md sec. 10.1). 0: not
  // known (then only extrapolated angles are bounded, by the table's top
  // rate), rad/s^2.
  double table_accel_max_rad_s2 = 0.0;
  // How far the table may be off its commanded profile (TableStatus::
  // commanded: a stepper's microstep and lag), deg. Between encoder
  // samples the angle is then the profile plus the encoders' offset from it,
  // interpolated: off by at most twice this, where a straight line through
  // the samples is off by a u (h - u) / 2 mid-turn (docs/design.md sec.
  // 10.1). Encoder samples further off the profile than that say the table
  // is not following it (a stall): the straight line then. Where twice it
  // is within an exact angle's tolerance (a count), a sample within
  // max_encoder_extrapolation_s of the newest encoder sample needs no later
  // one: its angle is extrapolated along the profile at once, that horizon
  // not cut to the table's acceleration. A stall that begins after the
  // newest sample is not seen by then, so an angle past it is off by up to
  // the profile's motion since it, and its 1-sigma says so: mid-turn such
  // angles are inexact, which is why the horizon stays 0 by default (the
  // daemon's motor loop follows the IMU's clock instead).
  // Negative: the profile is not used.
  double table_tracking_deg = -1.0;
  double max_encoder_wait_s = 0.02;  // hold an IMU sample at most this long (IMU time) for a later encoder sample, s
  // Do not hold an IMU sample whose time is at most this far past the newest
  // encoder sample (delay applied), that sample at most this far after the
  // one before: its table angles are extrapolated from that pair at once,
  // and not flagged encoder_extrapolated. The
  // error is the table's: a h (h + dt) / 2 with acceleration a, horizon h,
  // encoder interval dt (docs/design.md sec. 10.1); with
  // table_accel_max_rad_s2 known it is cut to the horizon at which that
  // stays within the tolerance of an exact table angle. 0: always hold, s.
  double max_encoder_extrapolation_s = 0.0;
  // An interval above gap_factor / imu_rate_hz is a gap: 1.5 makes one lost
  // sample a gap, bridged with the encoders. A sample's rate is its own
  // period's mean; applied over a missed one as well it is wrong by the
  // table's angular acceleration, which the fault matrix found 4 sigma off
  // with every fifth sample dropped mid-turn, -.
  double gap_factor = 1.5;
  double clock_jump_tolerance_s = 0.25;  // IMU and encoder clocks disagreeing by more than this is a clock jump, s
  // Encoder samples further apart than this do not give the table angle
  // between them (the table may have turned through a whole step): records
  // there are flagged table_unknown with a 1-sigma of 180 deg, s.
  double max_encoder_interval_s = 0.1;
  // --- interruptions (docs/design.md sec. 10.2) ---
  double max_bridge_s = 2.0;  // longest IMU gap the attitude is carried across; a longer one levels again, s
  double vehicle_rate_bound_deg_s = 5.0;  // vehicle rate assumed at most in a bridged gap: 1-sigma grows by it x gap
  // --- alignment ---
  InitialAttitude initial_attitude = InitialAttitude::kLevel;
  Attitude given_attitude;         // vehicle attitude for kGiven, deg
  double level_window_s = 128.0;   // levelling averages this much data, s (one rotation cycle: bias cancels)
  bool level_whole_cycles = true;  // the window spans whole rotation cycles (for the sigma model)
  // A levelling window that lost time (gaps, samples with the table angles a
  // guess) goes on, its 1-sigma grown by the bias left uncancelled there
  // (expected_level_accuracy: 2 x 5 mg x the lost fraction, 0.03 deg at
  // 5 %); beyond this fraction of level_window_s it starts over. Starting
  // over on every lost sample could keep levelling from ever ending, -.
  double level_max_missing_fraction = 0.25;
  double heading_deg = 0.0;  // heading from the external heading source, deg compass
  // False: no heading reference yet (a hardware run without one). The output
  // then flags the heading not known and gives it a 1-sigma of 180 deg until
  // set_heading() provides one; pitch and roll are unaffected.
  bool heading_known = true;
  // Gyrocompassing (kGyrocompass): alignment lasts until the fit has averaged
  // gyrocompass_budget_s, or ends at a cycle end once the heading 1-sigma is
  // at most gyrocompass_target_sigma_deg (0: the whole budget). The heading
  // comes from the whole rotation cycles within it (the bias decouples over
  // whole cycles only; a budget shorter than one cycle uses it all) and
  // becomes heading_deg and heading_sigma_deg.
  InitialHeading heading_source = InitialHeading::kGiven;
  double gyrocompass_budget_s = 1800.0;       // s
  double gyrocompass_target_sigma_deg = 0.0;  // deg, 0 = none
  // --- online gyro calibration (docs/design.md sec. 9) ---
  bool gyro_cal = false;                   // fit scale factor and misalignment from the table's turns and remove them
  TableGyroCalSettings gyro_cal_settings;  // its step detection, gates and forgetting
  // --- filter (docs/estimator.md) ---
  FilterKind filter = FilterKind::kPaper;  // "paper": strapdown only; "ekf": gravity-aided Kalman filter on top
  EkfSettings ekf;                         // its noise, gates and initial uncertainty
  // --- output ---
  int output_decimation = 1;  // a record for every Nth accepted IMU sample (the simulator's output interval), -
  // --- 1-sigma model, per angle ---
  double heading_sigma_deg = 0.5;          // heading source accuracy, deg
  double gyro_noise_rad_s_rthz = 1.57e-4;  // angle random walk N, rad/s/sqrt(Hz) (0.009 deg/s/sqrt(Hz))
  double accel_noise_m_s2_rthz = 0.0;      // accelerometer white noise, m/s^2/sqrt(Hz) (levelling sigma)
  double accel_bias_m_s2 = 0.049;          // accelerometer bias, m/s^2 (5 mg; static levelling sigma)
  double gyro_bias_rad_s = 7.27e-5;        // gyro bias, rad/s (15 deg/h): drift rate without rotation
  double rotation_residual_deg = 2.0;      // bounded error left by scale factor and misalignment with rotation, deg
  AhrsSettings ahrs;                       // latitude, coning, installation DCM C_b_r
};
template <FieldsOf<NavigatorSettings> T, typename F>
void for_each_field(T& n, F&& f) {
  auto& [imu_rate_hz, gyro_range_rad_s, accel_range_m_s2, saturation_fraction, encoder_delay_s, encoder_resolution_deg,
         table_accel_max_rad_s2, table_tracking_deg, max_encoder_wait_s, max_encoder_extrapolation_s, gap_factor,
         clock_jump_tolerance_s, max_encoder_interval_s, max_bridge_s, vehicle_rate_bound_deg_s, initial_attitude,
         given_attitude, level_window_s, level_whole_cycles, level_max_missing_fraction, heading_deg, heading_known,
         heading_source, gyrocompass_budget_s, gyrocompass_target_sigma_deg, gyro_cal, gyro_cal_settings, filter, ekf,
         output_decimation, heading_sigma_deg, gyro_noise_rad_s_rthz, accel_noise_m_s2_rthz, accel_bias_m_s2,
         gyro_bias_rad_s, rotation_residual_deg, ahrs] = n;
  f("imu_rate_hz", imu_rate_hz), f("gyro_range_rad_s", gyro_range_rad_s), f("accel_range_m_s2", accel_range_m_s2);
  f("saturation_fraction", saturation_fraction), f("encoder_delay_s", encoder_delay_s);
  f("encoder_resolution_deg", encoder_resolution_deg), f("table_accel_max_rad_s2", table_accel_max_rad_s2);
  f("table_tracking_deg", table_tracking_deg);
  f("max_encoder_wait_s", max_encoder_wait_s), f("max_encoder_extrapolation_s", max_encoder_extrapolation_s);
  f("gap_factor", gap_factor);
  f("clock_jump_tolerance_s", clock_jump_tolerance_s), f("max_encoder_interval_s", max_encoder_interval_s);
  f("max_bridge_s", max_bridge_s), f("vehicle_rate_bound_deg_s", vehicle_rate_bound_deg_s);
  f("initial_attitude", initial_attitude);
  f("given_attitude", given_attitude), f("level_window_s", level_window_s);
  f("level_whole_cycles", level_whole_cycles), f("level_max_missing_fraction", level_max_missing_fraction);
  f("heading_deg", heading_deg), f("heading_known", heading_known);
  f("heading_source", heading_source), f("gyrocompass_budget_s", gyrocompass_budget_s);
  f("gyrocompass_target_sigma_deg", gyrocompass_target_sigma_deg);
  f("gyro_cal", gyro_cal), f("gyro_cal_settings", gyro_cal_settings), f("filter", filter), f("ekf", ekf);
  f("output_decimation", output_decimation);
  f("heading_sigma_deg", heading_sigma_deg), f("gyro_noise_rad_s_rthz", gyro_noise_rad_s_rthz);
  f("accel_noise_m_s2_rthz", accel_noise_m_s2_rthz), f("accel_bias_m_s2", accel_bias_m_s2);
  f("gyro_bias_rad_s", gyro_bias_rad_s), f("rotation_residual_deg", rotation_residual_deg), f("ahrs", ahrs);
}

// What the table side reports to the estimator at each pass.
struct TableStatus {
  bool rotation_active = true;  // the table runs the rotary scheme
  // Scheme cycles completed since the scheme last started from home. A change
  // to a nonzero value is a cycle end: the table is home at rest and every
  // scale-factor and misalignment term has cancelled (docs/design.md sec. 5.4).
  std::uint32_t cycles_completed = 0;
  // What the table is commanded to do now (the motor's plan): the encoders'
  // angles are taken along it between their samples. Default: not known.
  TableSegment commanded;
  bool operator==(const TableStatus&) const = default;
};
template <FieldsOf<TableStatus> T, typename F>
void for_each_field(T& t, F&& f) {
  auto& [rotation_active, cycles_completed, commanded] = t;
  f("rotation_active", rotation_active), f("cycles_completed", cycles_completed), f("commanded", commanded);
}

enum class NavState : std::uint8_t { kWaiting, kAligning, kNavigating };
constexpr std::uint8_t enum_count(NavState) { return 3; }  // values, for decoders
const char* to_string(NavState s);

// Conditions of the last record, PX4 EKF2 style: one named boolean each.
struct NavFlags {
  bool aligned = false;               // levelling done, attitude valid
  bool rotation_active = true;        // the table runs the scheme (told by the caller)
  bool imu_gap = false;               // this sample followed a gap, bridged with the encoders
  bool clock_jump = false;            // the IMU clock jumped; its offset was re-estimated
  bool encoder_extrapolated = false;  // no encoder sample near this IMU time: angles extrapolated further than
                                      // max_encoder_extrapolation_s
  bool sample_rejected = false;       // the last input sample was rejected
  bool heading_known = true;          // the heading comes from a reference; false: its 1-sigma is 180 deg
  bool gyro_cal_valid = false;        // a gyro scale-factor/misalignment fit is being removed
  bool table_unknown = false;         // no encoder sample near this IMU time: vehicle attitude unknown (1-sigma 180)
  bool gravity_rejected = false;      // ekf: the last gravity measurement was gated out (the vehicle accelerates)
  bool gyrocompassing = false;        // aligning by gyrocompass: the heading is the north found so far, with its
                                      // 1-sigma (heading_known once the fit has one)
};
template <FieldsOf<NavFlags> T, typename F>
void for_each_field(T& fl, F&& f) {
  auto& [aligned, rotation_active, imu_gap, clock_jump, encoder_extrapolated, sample_rejected, heading_known,
         gyro_cal_valid, table_unknown, gravity_rejected, gyrocompassing] = fl;
  f("aligned", aligned), f("rotation_active", rotation_active), f("imu_gap", imu_gap), f("clock_jump", clock_jump);
  f("encoder_extrapolated", encoder_extrapolated), f("sample_rejected", sample_rejected);
  f("heading_known", heading_known), f("gyro_cal_valid", gyro_cal_valid), f("table_unknown", table_unknown);
  f("gravity_rejected", gravity_rejected), f("gyrocompassing", gyrocompassing);
}

struct NavCounters {
  std::uint64_t imu_accepted = 0;
  std::uint64_t rejected_nonfinite = 0;      // NaN or inf
  std::uint64_t rejected_out_of_range = 0;   // beyond full scale: corrupt
  std::uint64_t rejected_saturated = 0;      // at full scale: true value unknown
  std::uint64_t rejected_non_monotonic = 0;  // timestamp not after the previous one
  std::uint64_t gaps = 0;                    // gaps bridged
  std::uint64_t clock_jumps = 0;
  std::uint64_t encoder_extrapolated = 0;
  std::uint64_t encoder_rejected = 0;         // non-finite or non-monotonic encoder samples
  std::uint64_t pending_overflow = 0;         // IMU samples processed early because the hold queue was full
  std::uint64_t gyro_cal_steps_used = 0;      // table steps taken as rate references
  std::uint64_t gyro_cal_steps_rejected = 0;  // steps refused (too short, two gimbals, vehicle turning)
  std::uint64_t gyro_cal_updates = 0;         // fits applied at cycle ends
  std::uint64_t table_unknown = 0;            // records without a near encoder sample
  std::uint64_t realignments = 0;             // interruptions too long to carry the attitude across: levelled again
  std::uint64_t level_restarts = 0;           // levelling windows started over: lost over level_max_missing_fraction
  std::uint64_t gravity_updates = 0;          // ekf: gravity measurements applied
  std::uint64_t gravity_rejected_norm = 0;    // ... refused: | |f| - g | beyond the gate
  std::uint64_t gravity_rejected_chi2 = 0;    // ... refused by the innovation test
  std::uint64_t filter_resets = 0;            // ... non-finite covariance or state: reset, levelled again
  std::uint64_t rate_ref_updates = 0;         // ekf: the table's turns between two rests taken as a rate reference
  std::uint64_t rate_ref_rejected = 0;        // ... refused by the innovation test (the vehicle crept)
  std::uint64_t rejected() const {
    return rejected_nonfinite + rejected_out_of_range + rejected_saturated + rejected_non_monotonic;
  }
};
template <FieldsOf<NavCounters> T, typename F>
void for_each_field(T& c, F&& f) {
  auto& [imu_accepted, rejected_nonfinite, rejected_out_of_range, rejected_saturated, rejected_non_monotonic, gaps,
         clock_jumps, encoder_extrapolated, encoder_rejected, pending_overflow, gyro_cal_steps_used,
         gyro_cal_steps_rejected, gyro_cal_updates, table_unknown, realignments, level_restarts, gravity_updates,
         gravity_rejected_norm, gravity_rejected_chi2, filter_resets, rate_ref_updates, rate_ref_rejected] = c;
  f("imu_accepted", imu_accepted), f("rejected_nonfinite", rejected_nonfinite);
  f("rejected_out_of_range", rejected_out_of_range), f("rejected_saturated", rejected_saturated);
  f("rejected_non_monotonic", rejected_non_monotonic), f("gaps", gaps), f("clock_jumps", clock_jumps);
  f("encoder_extrapolated", encoder_extrapolated), f("encoder_rejected", encoder_rejected);
  f("pending_overflow", pending_overflow), f("gyro_cal_steps_used", gyro_cal_steps_used);
  f("gyro_cal_steps_rejected", gyro_cal_steps_rejected), f("gyro_cal_updates", gyro_cal_updates);
  f("table_unknown", table_unknown), f("realignments", realignments), f("level_restarts", level_restarts);
  f("gravity_updates", gravity_updates);
  f("gravity_rejected_norm", gravity_rejected_norm), f("gravity_rejected_chi2", gravity_rejected_chi2);
  f("filter_resets", filter_resets), f("rate_ref_updates", rate_ref_updates);
  f("rate_ref_rejected", rate_ref_rejected);
}

// One output record: fixed size, trivially copyable (rings, shared memory).
struct NavOutput {
  std::int64_t t_ns = 0;                    // IMU sample time, CLOCK_MONOTONIC ns (IMU clock offset removed)
  std::array<double, 4> q_d_n{1, 0, 0, 0};  // vehicle attitude quaternion d -> n, (w, x, y, z), w >= 0
  double pitch_deg = 0.0, roll_deg = 0.0, heading_deg = 0.0;  // vehicle attitude, 3-1-2, heading compass, deg
  std::array<double, 3> sigma_deg{};                          // 1-sigma estimate: pitch, roll, heading, deg
  std::array<double, 3> w_nd_d_rad_s{};                       // vehicle angular rate (Earth rate removed) in d, rad/s
  std::array<double, 3> f_d_m_s2{};                           // specific force in d, m/s^2
  std::array<double, 3> gyro_b_rad_s{};                       // the IMU sample as measured, b frame, rad/s
  std::array<double, 3> accel_b_m_s2{};                       // the IMU sample as measured, b frame, m/s^2
  std::array<double, 3> gyro_bias_b_rad_s{};                  // ekf: gyro bias estimate removed, b frame, rad/s
  std::array<double, 3> accel_bias_b_m_s2{};                  // ekf: accelerometer bias estimate, b frame, m/s^2
  TableAngles table;                                          // encoder angles at the IMU time, rad
  NavState state = NavState::kWaiting;
  NavFlags flags;
  NavCounters counters;
};
// The one list of NavOutput's fields: the record log's size, encoding,
// decoding and bit-exact comparison (the replay check) all come from it.
template <FieldsOf<NavOutput> T, typename F>
void for_each_field(T& o, F&& f) {
  auto& [t_ns, q_d_n, pitch_deg, roll_deg, heading_deg, sigma_deg, w_nd_d_rad_s, f_d_m_s2, gyro_b_rad_s, accel_b_m_s2,
         gyro_bias_b_rad_s, accel_bias_b_m_s2, table, state, flags, counters] = o;
  f("t_ns", t_ns), f("q_d_n", q_d_n), f("pitch_deg", pitch_deg), f("roll_deg", roll_deg);
  f("heading_deg", heading_deg), f("sigma_deg", sigma_deg);
  f("w_nd_d_rad_s", w_nd_d_rad_s), f("f_d_m_s2", f_d_m_s2), f("gyro_b_rad_s", gyro_b_rad_s);
  f("accel_b_m_s2", accel_b_m_s2), f("gyro_bias_b_rad_s", gyro_bias_b_rad_s);
  f("accel_bias_b_m_s2", accel_bias_b_m_s2), f("table", table), f("state", state), f("flags", flags),
      f("counters", counters);
}

// Why a sample was rejected (kNone: accepted).
enum class SampleFault : std::uint8_t { kNone, kNonFinite, kOutOfRange, kSaturated, kNonMonotonic };
// Validation alone, so that a source can count faults where they happen.
SampleFault check_imu_sample(const ImuSample& s, const NavigatorSettings& settings);

// Why the navigator cannot run with these settings (nullptr: it can): a
// gyrocompass start near the pole, or with no time budget or a bad target.
const char* navigator_settings_refusal(const NavigatorSettings& settings);
// Why Navigator::start_gyrocompass() would refuse with these settings, so a
// command can be refused before it is queued (nullptr: it would start).
const char* gyrocompass_start_refusal(const NavigatorSettings& settings);

class Navigator {
 public:
  // Throws std::invalid_argument with navigator_settings_refusal's reason.
  explicit Navigator(const NavigatorSettings& settings);

  // Starts over: levelling again, counters kept.
  void restart_alignment();
  // What the table reports (estimator_step calls this first in each pass):
  // whether it runs the scheme (it stops on a stall; this changes the error
  // model only, the integration is the same) and the cycle count, whose
  // changes are the moments the gyro calibration's fit may be applied.
  void set_table_status(const TableStatus& table);
  void set_rotation_active(bool active);
  // A heading from outside (command): while aligning it becomes the initial
  // heading; while navigating the vehicle attitude is re-headed at once,
  // pitch and roll kept. Either way the heading is known from then on, and a
  // gyrocompass alignment in progress ends with the levelling.
  void set_heading(double heading_deg);
  // A new installation calibration C_b_r: the IMU attitude is kept, so the
  // vehicle attitude takes the corrected installation from the next record.
  void set_installation(const Mat3& C_b_r);
  // North from the Earth rate again (the vehicle at rest, the table
  // rotating): aligns anew with the gyrocompass over its budget, the heading
  // unknown until it ends. Returns why not (nullptr: started), e.g. a
  // latitude too high or levelling not over whole cycles.
  const char* start_gyrocompass();

  void add_encoder(const EncoderSample& s);
  // Queues an IMU sample (rejected ones are counted and dropped). Returns false if rejected.
  bool add_imu(const ImuSample& s);
  // Processes the queued IMU samples whose encoder angles are known (or
  // waited for long enough), oldest first, up to the next one that makes a
  // record (settings.output_decimation); true when `out` was written.
  bool next(NavOutput& out);

  NavState state() const { return state_; }
  // IMU samples held for a later encoder sample (next() returned false with them queued).
  std::size_t pending_samples() const { return pending_count_; }
  const NavCounters& counters() const { return counters_; }
  const NavFlags& flags() const { return flags_; }
  const NavigatorSettings& settings() const { return s_; }
  const TableGyroCalibrator& gyro_cal() const { return gyro_cal_; }
  const AttitudeEkf& ekf() const { return ekf_; }
  // The gyrocompass fit so far (kGyrocompass while aligning; the last one after).
  GyrocompassEstimate gyrocompass_estimate() const;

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
    bool extrapolated = false;
    bool unknown = false;    // no encoder sample within max_encoder_interval_s: the angles are a guess
    double beyond_s = 0.0;   // extrapolated this far past the encoder samples around it, s
    double error_rad = 0.0;  // what each gimbal angle may be off by (interpolated or extrapolated), rad
    bool inexact = false;    // error_rad beyond one encoder count: no reference for levelling or calibration
  };
  // The table over one IMU interval: angles at its start and end, length.
  struct Interval {
    TableAngles start, end;
    double length_s = 0.0;
    // Where the table was at mid-interval: an IMU sample is the mean over
    // its interval, so it belongs in d with these angles, not the end's.
    TableAngles mid() const;
  };
  // Encoder angles true at IMU time t_ns (delay applied).
  Lookup table_at(std::int64_t t_ns) const;
  // r, the line through encoder samples a and b, w of the way from a (0..1,
  // clamped) at t_imu_ns: taken along the commanded profile where it is told.
  // False (r untouched) where it cannot.
  bool along_profile(const EncoderSample& a, const EncoderSample& b, std::int64_t t_imu_ns, double w, Lookup& r) const;
  // A sample at t_imu_ns may take its angles along the profile now, from the newest encoder pair.
  bool profile_holds_at(std::int64_t t_imu_ns) const;
  // The fastest the table may turn between encoder time from_ns and IMU
  // time t_imu_ns: twice the faster of what the encoders have shown and the
  // commanded segments' peaks (a stepper catching up a lag), rad/s; 0 when
  // neither is known.
  double table_rate_cap_rad_s(std::int64_t from_ns, std::int64_t t_imu_ns) const;
  // How far past the newest encoder sample (encoder time) an angle is exact
  // whatever the table did since, a stall included: where twice the rate
  // cap times that stays within an exact angle's tolerance, ns; 0: not known.
  std::int64_t just_past_ns(std::int64_t t_imu_ns) const;
  const EncoderSample& encoder(std::size_t age) const;  // 0 = newest
  // Integrates one sample; true when it makes a record (written to out).
  bool process(const Pending& p, NavOutput& out);
  // level_sigma_deg feeds the paper's 1-sigma model, ekf_tilt_sigma_deg the filter's start.
  void restart_levelling();  // a new levelling window, the table's rotation through it not yet broken
  void start_navigating(std::int64_t t_ns, double level_sigma_deg, double heading_sigma_deg, double ekf_tilt_sigma_deg);
  // ekf: the levelling window's accelerometer bias as the filter's start.
  void seed_filter_accel_bias(const LevelEstimate& level);
  // The IMU attitude while levelling, from the levelling so far (the gyro
  // calibration needs it only to remove the Earth rate).
  Mat3 provisional_C_b_n(const TableAngles& table) const;
  void fill_output(const ImuSample& s, const Vec3& gyro_rad_s, const Interval& iv, NavOutput& out) const;
  std::array<double, 3> sigma_deg(double t_s, const Mat3& C_d_n) const;
  // ekf: one IMU sample into the filter's window; at its end the gravity update.
  void ekf_step(const Vec3& gyro_rad_s, const Vec3& accel_m_s2, double dt_s, const TableAngles& table);
  bool ekf_on() const { return s_.filter == FilterKind::kEkf; }
  bool gyrocompassing() const { return heading_.source == InitialHeading::kGyrocompass; }
  // Levelled long enough, and the gyrocompass (if on) has spent its budget or met its target.
  bool alignment_done(double nominal_dt_s);
  // The tilt 1-sigma of the levelling so far (accelerometer noise, the bias
  // the window did not cancel).
  LevelAccuracy level_accuracy(const LevelEstimate& level) const;

  NavigatorSettings s_;  // as configured; what changes at run time is below
  // The heading reference: from the settings at the start, then from
  // set_heading(), a gyrocompass fit, or lost with the table angle.
  struct HeadingReference {
    InitialHeading source;
    double deg;        // compass
    double sigma_deg;  // its 1-sigma
    bool known;
  } heading_;
  // The table gyro calibration runs: gyro_cal, or forced on by
  // gyrocompassing (the misalignment's leak cancels over whole cycles only,
  // docs/estimator.md sec. 8.5).
  bool gyro_cal_on_;
  Ahrs ahrs_;
  Leveller leveller_;
  // The table ran the scheme through every sample of the levelling window:
  // only then does the accelerometer bias cancel (the whole-cycle sigma).
  bool level_table_rotated_ = true;
  double level_missing_s_ = 0.0;  // time this levelling window lost, s
  Gyrocompass gyrocompass_;
  double gyrocompass_next_check_s_ = 0.0;  // the next whole cycle to test the target sigma at, s
  Vec3 w_ie_n_rad_s_;
  TableGyroCalibrator gyro_cal_;
  AttitudeEkf ekf_;
  Mat3 ekf_window_C_d_n_ = Mat3::Identity();  // vehicle attitude at the filter window's start
  TableAngles ekf_window_table_;              // ... and the table's angles there
  double ekf_window_s_ = 0.0;                 // the window's length so far, s
  bool ekf_window_open_ = false;
  // The rate reference (docs/estimator.md sec. 4.6): the table has been
  // still this long, from this vehicle attitude; it turned since the clone.
  double rest_dwell_s_ = 0.0;
  Mat3 rest_dwell_start_C_d_n_ = Mat3::Identity();
  bool turned_since_clone_ = false;
  Quat q_b_r_;  // the installation C_b_r as a quaternion
  NavState state_ = NavState::kWaiting;
  NavFlags flags_;
  NavCounters counters_;
  // The fastest the table has been seen to turn (encoder differences), rad/s,
  // and what an extrapolated table angle may be off by in this record, deg.
  double table_rate_max_rad_s_ = 0.0;
  // The configured top acceleration when usable, else 0 (not known).
  double table_accel_max_rad_s2() const {
    const double a = s_.table_accel_max_rad_s2;
    return std::isfinite(a) && a > 0.0 ? a : 0.0;
  }
  double table_angle_sigma_deg_ = 0.0;  // what this sample's table angles may be off by, on the vehicle attitude
  double table_tolerance_rad_ = 0.0;    // a table angle off by more is inexact: one count, or a normal interpolation
  std::int64_t nominal_dt_ns_;
  std::int64_t encoder_delay_ns_;
  std::int64_t max_extrapolation_ns_;
  // Along the profile the angle stays exact however far it is extrapolated:
  // the configured horizon, not cut to the table's acceleration.
  std::int64_t max_profile_extrapolation_ns_;

  std::array<EncoderSample, kEncoderHistory> enc_{};
  std::size_t enc_count_ = 0, enc_head_ = 0;  // head: next write
  // The commanded segments told (TableStatus::commanded), newest last: as
  // many as pending samples and encoder history may reach back to.
  static constexpr std::size_t kSegmentHistory = 8;
  std::array<TableSegment, kSegmentHistory> segments_{};
  std::size_t segment_count_ = 0;
  void add_segment(const TableSegment& seg);
  // The commanded angles at t_ns (false: no segment told covers it).
  bool commanded_at(std::int64_t t_ns, TableAngles& out) const;

  std::array<Pending, kPending> pending_{};
  std::size_t pending_count_ = 0, pending_head_ = 0;  // head: oldest

  std::int64_t last_imu_t_ns_ = 0;    // last accepted (corrected) IMU time
  std::int64_t newest_imu_t_ns_ = 0;  // newest queued (corrected) IMU time
  bool have_imu_ = false;
  std::int64_t imu_clock_offset_ns_ = 0;  // subtracted from IMU stamps after a clock jump
  std::int64_t aligned_t_ns_ = 0;
  std::int64_t rotation_stopped_t_ns_ = -1;   // when rotation stopped, -1 while rotating
  std::uint32_t cycles_seen_ = 0;             // TableStatus::cycles_completed at the last pass
  int since_output_ = 0;                      // accepted samples since the last record
  TableAngles last_table_;                    // table angles at the last accepted IMU time
  bool last_table_unknown_ = true;            // ... and whether they were a guess
  bool last_table_inexact_ = true;            // ... or off by more than a count
  double last_table_error_rad_ = 0.0;         // ... what they may be off by, rad
  TableAngles last_known_table_;              // the last navigating sample whose table angles were measured ...
  Quat last_known_q_b_n_ = Quat::Identity();  // ... and the IMU attitude then
  double bridge_sigma_deg_ = 0.0;             // what bridged gaps may have hidden (vehicle rate bound x gap), deg
  double level_sigma_deg_ = 0.0;
};

}  // namespace rotahrs
