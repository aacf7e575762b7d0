#pragma once
// The daemon's configuration: one TOML file. Every key, its unit, default and
// range is declared once in config.cpp (the key table); `rotahrsd --list-keys`
// prints that table and docs/daemon.md reproduces it. The defaults are the
// simulated rig, so the daemon runs anywhere without a file.
//
// This header and config.cpp / config_mapping.cpp are the library
// rotahrs_daemon_config, which holds no threads: `rotahrs replay --config`
// takes its navigator settings from here without linking the daemon.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/rt.hpp"
#include "estimator/navigator.hpp"
#include "motor/scheme.hpp"
#include "motor/stepper_lines.hpp"
#include "sensors/iio_imu.hpp"

namespace rotahrs::daemon {

// The modes of the file, parsed into these when it is read: no string
// compares where they are used.
enum class LogLevel : std::uint8_t { kTrace, kDebug, kInfo, kWarn, kError };
enum class ImuBackend : std::uint8_t { kSim, kIio, kReplay };
enum class MotorBackend : std::uint8_t { kSim, kGpiod, kReplay };
enum class EncoderKind : std::uint8_t { kOpenLoop, kCounter, kQuadrature };
enum class LevelMode : std::uint8_t { kCycle, kStatic };
// kNone: no heading reference yet; the navigator flags the heading unknown
// (1-sigma 180 deg) until a set-heading command. kGyrocompass: north from
// the Earth rate while aligning (docs/estimator.md sec. 8).
enum class HeadingSource : std::uint8_t { kNone, kConfig, kSim, kGyrocompass };

// One list per mode: its tokens in the file. Parsing, the --list-keys range
// text and to_string all come from it, so they cannot disagree.
template <class E>
struct ModeToken {
  E value;
  const char* text;
};
template <class E>
struct ModeTokens;  // specialised per mode: static constexpr std::array<ModeToken<E>, N> list
template <>
struct ModeTokens<LogLevel> {
  static constexpr std::array<ModeToken<LogLevel>, 5> list{{{LogLevel::kTrace, "trace"},
                                                            {LogLevel::kDebug, "debug"},
                                                            {LogLevel::kInfo, "info"},
                                                            {LogLevel::kWarn, "warn"},
                                                            {LogLevel::kError, "error"}}};
};
template <>
struct ModeTokens<ImuBackend> {
  static constexpr std::array<ModeToken<ImuBackend>, 3> list{
      {{ImuBackend::kSim, "sim"}, {ImuBackend::kIio, "iio"}, {ImuBackend::kReplay, "replay"}}};
};
template <>
struct ModeTokens<MotorBackend> {
  static constexpr std::array<ModeToken<MotorBackend>, 3> list{
      {{MotorBackend::kSim, "sim"}, {MotorBackend::kGpiod, "gpiod"}, {MotorBackend::kReplay, "replay"}}};
};
template <>
struct ModeTokens<EncoderKind> {
  static constexpr std::array<ModeToken<EncoderKind>, 3> list{{{EncoderKind::kOpenLoop, "open-loop"},
                                                               {EncoderKind::kCounter, "counter"},
                                                               {EncoderKind::kQuadrature, "quadrature"}}};
};
template <>
struct ModeTokens<FilterKind> {
  static constexpr std::array<ModeToken<FilterKind>, 2> list{
      {{FilterKind::kPaper, to_string(FilterKind::kPaper)}, {FilterKind::kEkf, to_string(FilterKind::kEkf)}}};
};
template <>
struct ModeTokens<motor::GpioBias> {
  static constexpr std::array<ModeToken<motor::GpioBias>, 4> list{{{motor::GpioBias::kAsIs, "as-is"},
                                                                   {motor::GpioBias::kDisable, "disable"},
                                                                   {motor::GpioBias::kPullUp, "pull-up"},
                                                                   {motor::GpioBias::kPullDown, "pull-down"}}};
};
template <>
struct ModeTokens<LevelMode> {
  static constexpr std::array<ModeToken<LevelMode>, 2> list{
      {{LevelMode::kCycle, "cycle"}, {LevelMode::kStatic, "static"}}};
};
template <>
struct ModeTokens<HeadingSource> {
  static constexpr std::array<ModeToken<HeadingSource>, 4> list{{{HeadingSource::kNone, "none"},
                                                                 {HeadingSource::kConfig, "config"},
                                                                 {HeadingSource::kSim, "sim"},
                                                                 {HeadingSource::kGyrocompass, "gyrocompass"}}};
};

template <class E>
concept ConfigMode = requires {
  ModeTokens<E>::list;
};

template <ConfigMode E>
constexpr const char* to_string(E v) {
  for (const auto& t : ModeTokens<E>::list)
    if (t.value == v) return t.text;
  return "?";
}
template <ConfigMode E>
constexpr std::optional<E> parse_mode(std::string_view text) {
  for (const auto& t : ModeTokens<E>::list)
    if (text == t.text) return t.value;
  return std::nullopt;
}

// A bad file, key or value; the message names the file, key and line.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DaemonSettings {
  std::string state_dir;  // "" = $STATE_DIRECTORY (systemd), else /var/lib/rotahrsd
  std::string log_file;   // "" = stderr only (the journal under systemd)
  LogLevel log_level = LogLevel::kInfo;
  double shutdown_bound_s = 20.0;  // SIGTERM to exit, s; parking gets this minus 1 s
  double status_interval_s = 1.0;  // attitude log line period, s
  double run_for_s = 0.0;          // stop by itself after this, s; 0 = run until signalled
  bool lock_memory = true;         // mlockall at start
  int prefault_stack_kib = 256;    // stack prefaulted per real-time thread, KiB
};

struct RingSettings {
  int imu_capacity = 256;       // IMU -> estimator samples
  int encoder_capacity = 1024;  // motor -> estimator samples
  int output_capacity = 1024;   // estimator -> publisher records
  int event_capacity = 256;     // each real-time thread -> housekeeping events
};

struct ImuSettings {
  ImuBackend backend = ImuBackend::kSim;
  double rate_hz = 200.0;            // Hz
  double gyro_range_deg_s = 2000.0;  // full scale, deg/s
  double accel_range_g = 16.0;       // full scale, g
  double stale_timeout_s = 0.1;      // no sample for this long: IMU stale, s
  sensors::IioImuSettings iio;       // backend "iio": device, sysfs root, rate, buffer (sensors/iio_imu.hpp)
  ThreadRtSettings thread{80, -1};
};

// Backend motor.backend = "gpiod" (docs/hardware.md): a step/dir driver per
// axis on GPIO lines. A line is an offset on the chip ("17") or a line name.
struct GpiodAxisSettings {
  std::string step, dir;          // required
  std::string enable, home;       // "" = not wired (driver always enabled; no home switch)
  double gear_ratio = 1.0;        // motor revolutions per table revolution
  bool invert_direction = false;  // dir asserted turns the table negatively
};
struct GpiodTableSettings {
  std::string chip = "gpiochip0";                      // chip name, /dev path, number or label
  bool active_low = false;                             // step, dir and enable asserted = electrically low
  bool home_active_low = true;                         // home switches asserted = low (switch to ground, pull-up)
  motor::GpioBias home_bias = motor::GpioBias::kAsIs;  // home switches' pull; as-is = what the pin controller has
  double steps_per_rev = 200.0;                        // motor full steps per revolution
  int microstepping = 16;                              // driver microsteps per full step
  double pulse_width_us = 5.0;                         // step high time, and the minimum low time after it, us
  double dir_setup_us = 20.0;                          // dir stable before a step edge, us
  double max_rate_deg_s = 90.0;    // fastest table rate followed; sizes the pulse budget per motor period, deg/s
  GpiodAxisSettings outer, inner;  // outer = z gimbal, inner = y gimbal
};

// Table angle measurement of the gpiod backend.
struct EncoderAxisSettings {
  std::string counter;      // kind "counter": counter device (counter0) or absolute sysfs path
  std::string a, b;         // kind "quadrature": the A and B lines (offset or name)
  double offset_deg = 0.0;  // table angle at count 0, deg
  int direction = 1;        // +1: counts grow with the right-handed table angle; -1: reversed
};
struct EncoderSettings {
  EncoderKind kind = EncoderKind::kOpenLoop;      // the step count, a Linux counter device, GPIO quadrature edges
  double counts_per_rev = 4096.0;                 // counts per table revolution after x4 decoding and gearing
  std::string chip;                               // quadrature lines' chip; "" = motor.gpiod.chip
  std::filesystem::path sysfs_root = "/sys";      // counters under <root>/bus/counter/devices
  std::string function = "quadrature x4";         // written to countN/function; "" = leave as is
  std::int64_t ceiling = 0;                       // countN/ceiling, counts (wraps to 0 above it); 0 = leave as is
  motor::GpioBias bias = motor::GpioBias::kAsIs;  // A and B lines' pull (quadrature)
  EncoderAxisSettings outer, inner;
};

struct MotorSettings {
  MotorBackend backend = MotorBackend::kSim;
  double rate_hz = 200.0;        // step/encoder loop rate, Hz (sim: one encoder sample per IMU sample)
  double step_duration_s = 8.0;  // one 180 deg scheme step, s
  // The rotary scheme's gimbal and sense per step (motor.scheme); every step
  // turns 180 deg in step_duration_s: use rotary_scheme(), which applies it.
  motor::RotaryScheme scheme = motor::RotaryScheme::paper16();
  double stall_threshold_deg = 2.0;      // encoder vs command beyond this ...
  double stall_time_s = 0.2;             // ... for this long is a stall, s
  double stall_retry_s = 5.0;            // after a stall, try homing again after this, s
  double home_rate_deg_s = 45.0;         // peak rate when homing and parking, deg/s
  double home_tolerance_deg = 0.2;       // parked when both encoders are this close to zero, deg
  double encoder_resolution_deg = 0.03;  // simulated encoder quantisation, deg
  // How far a real table may be off its commanded profile (microstep, lag),
  // deg: the estimator takes the encoders' angles along the profile within
  // it (NavigatorSettings::table_tracking_deg). The simulated table follows
  // its plan exactly (0); a replayed one is another run's, not this plan's.
  double tracking_deg = 0.1;
  // Keep the loop's deadlines just before the IMU's samples (daemon/rt.hpp
  // PhaseLock) when rate_hz is a whole multiple of the IMU's: a sample's
  // encoder sample is then there when the estimator wakes for it, on an IMU
  // on its own clock too (no phase walk).
  bool follow_imu = true;
  GpiodTableSettings gpiod;  // backend "gpiod"
  EncoderSettings encoder;   // backend "gpiod": how the table angles are measured
  ThreadRtSettings thread{70, -1};
};

struct EstimatorSettings {
  double poll_rate_hz = 200.0;               // estimator passes without IMU samples, Hz (each sample wakes it)
  LevelMode level_mode = LevelMode::kCycle;  // kCycle: one rotation cycle, rotating; kStatic: table held
  double static_level_s = 10.0;              // levelling window in static mode, s
  // kConfig: heading_deg; kSim: the simulator's truth; kNone: unknown until set-heading.
  // Not given in the file: kSim on the simulated rig, kNone otherwise.
  HeadingSource heading_source = HeadingSource::kSim;
  double heading_deg = 0.0;  // deg compass, for heading_source = "config"
  // delay, wait, gap, sigma model, latitude, gyro_cal, filter; the daemon
  // runs the Kalman filter unless told otherwise.
  NavigatorSettings nav = [] {
    NavigatorSettings n;
    n.filter = FilterKind::kEkf;
    // max_encoder_extrapolation_s stays 0, though it would end the phase
    // walk of an IMU on its own clock (docs/performance.md): replays of one
    // recorded DaemonGyroCal run under load (8 s steps) with and without
    // 10 ms put a record 6.2 sigma off (roll 0.21 deg, 1-sigma 0.034)
    // against 0.59 sigma at most, and 2 s steps doubled the roll error.
    // That is the line through the encoder samples. Along the commanded
    // profile the angle past the newest encoder sample is exact unless the
    // table stalled since, which no sample before the next one shows; the
    // motor loop follows the IMU's clock instead (motor.follow_imu).
    n.max_encoder_extrapolation_s = 0.0;
    return n;
  }();
  std::string calibration_file;  // installation calibration; "" = <state_dir>/calibration.toml if it exists
  ThreadRtSettings thread{60, -1};
};

struct SimSettings {
  double latitude_deg = 30.0;                                   // deg
  double pitch_deg = 2.0, roll_deg = -1.0, heading_deg = 30.0;  // static vehicle attitude, deg
  double gyro_bias_deg_h = 15.0;                                // constant gyro bias, deg/h (all axes)
  double gyro_scale_factor_ppm = 2000.0;                        // ppm (all axes)
  double gyro_misalignment_deg = 0.6;                           // deg, signs of docs/design.md sec. 6.2
  double gyro_noise_deg_s_rthz = 0.0;                           // white noise, deg/s/sqrt(Hz)
  double accel_bias_mg = 5.0;                                   // constant accelerometer bias, mg (all axes)
  double accel_noise_ug_rthz = 0.0;                             // white noise, ug/sqrt(Hz)
  double encoder_delay_s = 0.0;                                 // the encoder reports the angle this much earlier, s
  // The IMU's own crystal against CLOCK_MONOTONIC, ppm: its samples come
  // 1 + ppm 1e-6 times as often as imu.rate_hz says, each stamped at data
  // ready on CLOCK_MONOTONIC, as an IIO device's are (issue 15).
  double imu_clock_ppm = 0.0;
  std::uint64_t seed = 1;
  // True installation error C_b_r of the simulated IMU, 3-1-2 angles (deg).
  double install_pitch_deg = 0.0, install_roll_deg = 0.0, install_yaw_deg = 0.0;
};

// The installation calibration on the live table (command "calibrate"):
// motor::make_calibration_plan with these, then calibrate_installation.
struct CalibrationSettings {
  double settle_s = 2.0;          // still time after each move before averaging, s
  double dwell_s = 10.0;          // averaging window per direction, s (>= 2)
  double peak_rate_deg_s = 30.0;  // peak table rate of the moves, deg/s
};

// Shared-memory snapshot and DDS (docs/dds.md, docs/snapshot-layout.md).
struct OutputSettings {
  std::string shm_name = "rotahrs";  // shm_open name without '/'; "" = no snapshot
  int shm_mode = 0640;               // segment permissions, exactly (octal in the file: 0o640)
  std::string shm_group;             // group owner by name; "" = the daemon's group
  bool dds_enabled = true;
  int dds_domain = -1;                         // DDS domain id; -1 = the Cyclone configuration's (CYCLONEDDS_URI)
  std::string dds_config;                      // Cyclone XML file instead of CYCLONEDDS_URI; "" = CYCLONEDDS_URI
  std::string command_clients;                 // comma-separated client_ids allowed to command; "" = any
  std::string ros_imu_topic = "/rotahrs/imu";  // ROS 2 name of the sensor_msgs/Imu topic
  std::string imu_frame_id = "rotahrs_base";   // header.frame_id of the Imu messages
  double attitude_rate_hz = 50.0;              // rotahrs/attitude and the ROS Imu topic, Hz
  double imu_raw_rate_hz = 0.0;                // rotahrs/imu_raw, Hz; 0 = off
  double status_rate_hz = 1.0;                 // rotahrs/status besides on every change, Hz
  bool ros_diagnostics = true;                 // diagnostic_msgs/DiagnosticArray on rt/diagnostics at 1 Hz
};

// NMEA 0183 output (docs/nmea.md): PASHR, HDT and ROT at rate_hz to a UDP
// peer and/or a serial device; off while both are "".
struct NmeaSettings {
  std::string talker = "IN";  // talker ID of HDT and ROT: IN, integrated navigation
  double rate_hz = 10.0;      // epochs per second, Hz (on the record clock)
  std::string udp_address;    // "a.b.c.d:port", IPv4 unicast; "" = no UDP
  std::string serial_device;  // e.g. /dev/ttyUSB0; "" = no serial output
  int serial_baud = 38400;    // one of the termios rates 4800 .. 921600
};
// The longest epoch format_nmea_epoch writes (daemon/nmea.hpp; a test holds
// it to this), bytes: sizes the check of nmea.rate_hz against the baud rate.
inline constexpr int kNmeaSerialEpochBytes = 128;
// The termios rates nmea.serial_baud accepts.
inline constexpr std::array<int, 9> kNmeaBaudRates{4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600};

// Fault injection for tests and demos (daemon time from start, s; < 0 = off).
struct FaultSettings {
  double stall_at_s = -1.0, stall_for_s = 0.0;      // the table stops following
  double imu_gap_at_s = -1.0, imu_gap_for_s = 0.0;  // no IMU samples
  double bad_samples_at_s = -1.0;                   // NaN, out-of-range, saturated in turn
  int bad_samples_count = 0;
  double clock_jump_at_s = -1.0, clock_jump_s = 0.0;  // IMU stamps jump by this, s
};

// The record log (docs/hardware.md, "Record log"): what the estimator consumed
// and produced, for `rotahrs replay`.
struct RecordSettings {
  bool enabled = false;
  std::string prefix;                      // files <prefix>-<UTC time>.NNNNNN.rlog; "" = <state_dir>/rotahrsd
  std::int64_t max_file_bytes = 64 << 20;  // rotate before a file would exceed this, bytes
  int ring_capacity = 8192;                // estimator -> recorder ring, records (the recorder drains it every 20 ms)
};

// Backends "replay": a record log played in real time (original pacing).
struct ReplaySettings {
  std::string log;  // a log prefix (<prefix>.NNNNNN.rlog) or one .rlog file
};

struct DaemonConfig {
  std::string source = "<built-in sim defaults>";
  DaemonSettings daemon;
  RingSettings rings;
  ImuSettings imu;
  MotorSettings motor;
  EstimatorSettings estimator;
  SimSettings sim;
  FaultSettings fault;
  CalibrationSettings calibration;
  OutputSettings outputs;
  NmeaSettings nmea;
  RecordSettings record;
  ReplaySettings replay;
};

// Both backends simulated: the simulator's truth exists (sim-only keys allowed).
inline bool simulated_rig(const DaemonConfig& c) {
  return c.imu.backend == ImuBackend::kSim && c.motor.backend == MotorBackend::kSim;
}
// Either backend simulated: the simulated world (SimRig, shared plan) is needed.
inline bool uses_sim_world(const DaemonConfig& c) {
  return c.imu.backend == ImuBackend::kSim || c.motor.backend == MotorBackend::kSim;
}

// What the outputs say the samples are: the simulated rig if either backend
// is simulated (a simulated table under a real IMU is no vehicle attitude
// either), a replay if either plays a record log, hardware only if both are.
inline DataSource data_source(const DaemonConfig& c) {
  if (uses_sim_world(c)) return DataSource::kSim;
  if (c.imu.backend == ImuBackend::kReplay || c.motor.backend == MotorBackend::kReplay) return DataSource::kReplay;
  return DataSource::kHardware;
}

// Parses and checks a file / text. Throws ConfigError naming key and line.
// A file must be a regular file (or a readable stream) of at most
// kMaxConfigBytes holding at least one key or section; text is bounded in
// size and in key depth before the TOML parser sees it.
inline constexpr std::size_t kMaxConfigBytes = std::size_t{1} << 20;
inline constexpr int kMaxConfigDepth = 16;  // dotted-key parts, nested arrays and inline tables
DaemonConfig load_config(const std::string& path);
DaemonConfig parse_config(const std::string& toml_text, const std::string& source);

// What the configuration means to the other parts (config_mapping.cpp).
// The rotary scheme of motor.scheme with motor.step_duration_s applied.
motor::RotaryScheme rotary_scheme(const MotorSettings& motor);
// The navigator's settings: rates and ranges of [imu], the levelling window
// of level_mode (one cycle of the scheme, or static_level_s), the heading source.
NavigatorSettings navigator_settings(const DaemonConfig& cfg);

struct KeyDoc {
  std::string key, type, unit, default_value, range, help;
};
// Every key, for --list-keys and the documentation.
std::vector<KeyDoc> config_keys();

}  // namespace rotahrs::daemon
