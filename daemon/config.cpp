#include "daemon/config.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <toml++/toml.h>

namespace rotahrs::daemon {
namespace {

// One key: where it lives in DaemonConfig, its unit, range and meaning.
// Reading, range checks, defaults and documentation all come from here.
struct Key {
  KeyDoc doc;
  std::function<void(DaemonConfig&, const toml::node&, const std::string& where)> read;
};

std::string where_of(const std::string& source, const toml::node& n) {
  return source + ":" + std::to_string(n.source().begin.line);
}

[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& what) {
  throw ConfigError(where + ": key '" + key + "': " + what);
}

std::string number_text(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// Streams rather than operator+ chains: GCC 12 warns falsely (-Wrestrict) on those.
template <typename T>
std::string range_text(T lo, T hi) {
  std::ostringstream o;
  o << '[' << lo << ", " << hi << ']';
  return o.str();
}

class KeyTable {
 public:
  using Cfg = DaemonConfig;

  void number(const char* key, const char* unit, double lo, double hi, const char* help, double& (*field)(Cfg&)) {
    Cfg defaults;
    add(key, "number", unit, number_text(field(defaults)), range_text(lo, hi), help,
        [=](Cfg& c, const toml::node& n, const std::string& w) {
          const std::optional<double> v = n.value<double>();
          if (!v || n.is_boolean()) fail(w, key, "expected a number");
          if (!std::isfinite(*v) || *v < lo || *v > hi)
            fail(w, key, "must be in " + range_text(lo, hi) + " " + unit + ", got " + number_text(*v));
          field(c) = *v;
        });
  }

  template <typename Int>
  void integer(const char* key, const char* unit, std::int64_t lo, std::int64_t hi, const char* help,
               Int& (*field)(Cfg&)) {
    Cfg defaults;
    add(key, "integer", unit, std::to_string(field(defaults)), range_text(lo, hi), help,
        [=](Cfg& c, const toml::node& n, const std::string& w) {
          if (!n.is_integer()) fail(w, key, "expected an integer");
          const std::int64_t v = **n.as_integer();
          if (v < lo || v > hi) fail(w, key, "must be in " + range_text(lo, hi) + ", got " + std::to_string(v));
          field(c) = static_cast<Int>(v);
        });
  }

  void boolean(const char* key, const char* help, bool& (*field)(Cfg&)) {
    Cfg defaults;
    add(key, "bool", "-", field(defaults) ? "true" : "false", "true, false", help,
        [=](Cfg& c, const toml::node& n, const std::string& w) {
          if (!n.is_boolean()) fail(w, key, "expected true or false");
          field(c) = **n.as_boolean();
        });
  }

  // check: empty for a good value, else what is wrong with it.
  void string(const char* key, const char* help, std::string& (*field)(Cfg&),
              std::string (*check)(const std::string&) = nullptr, const char* range = "any") {
    Cfg defaults;
    add(key, "string", "-", "\"" + field(defaults) + "\"", range, help,
        [=](Cfg& c, const toml::node& n, const std::string& w) {
          if (!n.is_string()) fail(w, key, "expected a string");
          std::string v(**n.as_string());
          if (check != nullptr)
            if (const std::string bad = check(v); !bad.empty()) fail(w, key, bad);
          field(c) = std::move(v);
        });
  }

  // A mode: one of the tokens of ModeTokens<E> (config.hpp), parsed into E.
  // default_text: for a default that depends on other keys.
  template <ConfigMode E>
  void choice(const char* key, const char* help, E& (*field)(Cfg&), const char* default_text = nullptr) {
    Cfg defaults;
    std::string range;
    for (const auto& t : ModeTokens<E>::list) range += (range.empty() ? "" : ", ") + std::string(t.text);
    add(key, "string", "-", default_text ? default_text : "\"" + std::string(to_string(field(defaults))) + "\"", range,
        help, [=](Cfg& c, const toml::node& n, const std::string& w) {
          if (!n.is_string()) fail(w, key, "expected a string");
          const std::string v = **n.as_string();
          const std::optional<E> e = parse_mode<E>(v);
          if (!e) fail(w, key, "must be one of " + range + ", got \"" + v + "\"");
          field(c) = *e;
        });
  }

  // The rotary scheme as step tokens, with the scenarios' parser and checks
  // (motor::RotaryScheme::from_tokens). Angle and duration are not part of
  // the key: each step turns 180 deg in motor.step_duration_s.
  void scheme(const char* key, const char* help, motor::RotaryScheme& (*field)(Cfg&)) {
    Cfg defaults;
    std::ostringstream def;  // not operator+: GCC 12 -Wrestrict (see range_text)
    const std::vector<motor::SchemeStep>& steps = field(defaults).steps;
    def << "paper16 [";
    for (std::size_t i = 0; i < steps.size(); ++i) def << (i == 0 ? "" : " ") << motor::step_token(steps[i]);
    def << ']';
    add(key, "strings", "-", def.str(), "z+, z-, y+, y-; back home each cycle", help,
        [=](Cfg& c, const toml::node& n, const std::string& w) {
          const toml::array* a = n.as_array();
          if (a == nullptr) fail(w, key, "expected an array of step tokens, e.g. [\"z+\", \"y+\", \"z-\", \"y-\"]");
          std::vector<std::string> tokens;
          for (const toml::node& t : *a) {
            if (!t.is_string()) fail(where_of(c.source, t), key, "expected step tokens (strings) such as \"z+\"");
            tokens.emplace_back(**t.as_string());
          }
          try {
            field(c) = motor::RotaryScheme::from_tokens(tokens, 180.0, c.motor.step_duration_s, 0.0);
          } catch (const std::invalid_argument& e) {
            fail(w, key, e.what());
          }
        });
  }

  void path(const char* key, const char* help, std::filesystem::path& (*field)(Cfg&)) {
    Cfg defaults;
    std::ostringstream def;  // not operator+: GCC 12 -Wrestrict (see range_text)
    def << '"' << field(defaults).string() << '"';
    add(key, "string", "-", def.str(), "a path", help, [=](Cfg& c, const toml::node& n, const std::string& w) {
      if (!n.is_string()) fail(w, key, "expected a string (a path)");
      field(c) = std::string(**n.as_string());
    });
  }

  const std::map<std::string, Key>& keys() const { return keys_; }
  const std::vector<std::string>& order() const { return order_; }

 private:
  void add(const char* key, const char* type, const char* unit, std::string def, std::string range, const char* help,
           std::function<void(Cfg&, const toml::node&, const std::string&)> read) {
    keys_[key] = Key{{key, type, unit, std::move(def), std::move(range), help}, std::move(read)};
    order_.push_back(key);
  }
  std::map<std::string, Key> keys_;
  std::vector<std::string> order_;
};

// Field accessors as captureless lambdas (convertible to function pointers).
// outputs.shm_name: "" (off) or what the snapshot writer's shm_open takes
// (ipc/snapshot.cpp: 1..200 characters, no '/'), printable, no blanks at the ends.
std::string check_shm_name(const std::string& v) {
  if (v.empty()) return {};
  std::ostringstream got;  // not operator+: GCC 12 -Wrestrict (see range_text)
  got << ", got \"" << v << "\" (" << v.size() << " characters)";
  if (v.size() > 200) return "must be at most 200 characters (shm_open name)" + got.str();
  if (v.find('/') != std::string::npos) return "must not contain '/' (a shm_open name, not a path)" + got.str();
  for (const char ch : v)
    if (const auto u = static_cast<unsigned char>(ch); u < 0x21 || u > 0x7e)
      return std::string("must be printable ASCII without blanks") + got.str();
  if (v == "." || v == "..") return "must not be \".\" or \"..\"" + got.str();
  return {};
}

// nmea.talker: the two letters after '$' (IN, HE, GP, ...).
std::string check_talker(const std::string& v) {
  if (v.size() == 2 && std::isupper(static_cast<unsigned char>(v[0])) && std::isupper(static_cast<unsigned char>(v[1])))
    return {};
  return "must be two upper-case letters A-Z (e.g. \"IN\"), got \"" + v + "\"";
}

// nmea.udp_address: "" or "a.b.c.d:port", an IPv4 unicast address (sent to
// one peer; a broadcast or multicast group would reach every host on the link).
std::string check_udp_address(const std::string& v) {
  if (v.empty()) return {};
  const std::string bad = "must be \"a.b.c.d:port\" (IPv4 unicast, port 1..65535), got \"" + v + "\"";
  const std::size_t colon = v.rfind(':');
  if (colon == std::string::npos || colon + 1 >= v.size() || v.size() - colon > 6) return bad;
  in_addr addr{};
  if (::inet_pton(AF_INET, v.substr(0, colon).c_str(), &addr) != 1) return bad;
  for (std::size_t i = colon + 1; i < v.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(v[i]))) return bad;
  const long port = std::stol(v.substr(colon + 1));
  if (port < 1 || port > 65535) return bad;
  const std::uint32_t host = ntohl(addr.s_addr);
  if (host == 0 || host == 0xffffffffu || (host >> 28) == 0xe) return bad + ": not a unicast address";
  return {};
}

#define FIELD(expr)                \
  +[](DaemonConfig & c) -> auto& { \
    return c.expr;                 \
  }

const KeyTable& table() {
  static const KeyTable t = [] {
    KeyTable k;
    // [daemon]
    k.string("daemon.state_dir", "state file directory; \"\" = $STATE_DIRECTORY, else /var/lib/rotahrsd",
             FIELD(daemon.state_dir));
    k.string("daemon.log_file", "log file besides stderr; \"\" = stderr only (the journal)", FIELD(daemon.log_file));
    k.choice("daemon.log_level", "log level", FIELD(daemon.log_level));
    k.number("daemon.shutdown_bound_s", "s", 2.0, 600.0, "SIGTERM to exit at most; parking gets this minus 1 s",
             FIELD(daemon.shutdown_bound_s));
    k.number("daemon.status_interval_s", "s", 0.1, 3600.0, "period of the attitude log line",
             FIELD(daemon.status_interval_s));
    k.number("daemon.run_for_s", "s", 0.0, 1e9, "stop by itself (as on SIGTERM) after this; 0 = never",
             FIELD(daemon.run_for_s));
    k.boolean("daemon.lock_memory", "mlockall(MCL_CURRENT|MCL_FUTURE) at start", FIELD(daemon.lock_memory));
    k.integer("daemon.prefault_stack_kib", "KiB", 16, 65536, "stack prefaulted by each real-time thread",
              FIELD(daemon.prefault_stack_kib));
    // [rings]
    k.integer("rings.imu_capacity", "samples", 8, 1 << 20, "IMU -> estimator ring", FIELD(rings.imu_capacity));
    k.integer("rings.encoder_capacity", "samples", 8, 1 << 20, "motor -> estimator ring",
              FIELD(rings.encoder_capacity));
    k.integer("rings.output_capacity", "records", 8, 1 << 20, "estimator -> publisher ring",
              FIELD(rings.output_capacity));
    k.integer("rings.event_capacity", "events", 8, 1 << 20, "each real-time thread -> housekeeping events",
              FIELD(rings.event_capacity));
    // [imu]
    k.choice("imu.backend", "IMU source: simulator, Linux IIO device, or a record log (replay.log)",
             FIELD(imu.backend));
    k.number("imu.rate_hz", "Hz", 10.0, 4000.0, "IMU sample rate", FIELD(imu.rate_hz));
    k.number("imu.gyro_range_deg_s", "deg/s", 1.0, 1e5, "gyro full scale", FIELD(imu.gyro_range_deg_s));
    k.number("imu.accel_range_g", "g", 1.0, 1000.0, "accelerometer full scale", FIELD(imu.accel_range_g));
    k.number("imu.stale_timeout_s", "s", 0.005, 60.0, "no sample for this long: IMU stale", FIELD(imu.stale_timeout_s));
    k.integer("imu.priority", "-", 0, 99, "SCHED_FIFO priority of the IMU thread; 0 = ordinary",
              FIELD(imu.thread.priority));
    k.integer("imu.cpu", "-", -1, 1023, "CPU the IMU thread is pinned to; -1 = any", FIELD(imu.thread.cpu));
    // [imu.iio] (imu.backend = "iio"; docs/hardware.md)
    k.string("imu.iio.device",
             "IIO device name as the kernel gives it (adis16475-2, icm42688-gyro), a prefix ending in * "
             "(one device must match) or absolute sysfs directory",
             FIELD(imu.iio.device));
    k.string("imu.iio.accel_device", "second device of drivers that split gyro and accel (icm42688-accel); \"\" = none",
             FIELD(imu.iio.accel_device));
    k.path("imu.iio.sysfs_root", "sysfs root; devices under <root>/bus/iio/devices", FIELD(imu.iio.sysfs_root));
    k.path("imu.iio.dev_root", "device nodes <dev_root>/iio:deviceN", FIELD(imu.iio.dev_root));
    k.number("imu.iio.sampling_frequency_hz", "Hz", 0.0, 100000.0, "written to sampling_frequency; 0 = leave as is",
             FIELD(imu.iio.sampling_frequency_hz));
    k.integer("imu.iio.buffer_length", "records", 2, 1 << 20, "kernel buffer (buffer/length)",
              FIELD(imu.iio.buffer_length));
    k.integer("imu.iio.watermark", "records", 0, 1 << 16, "records per wake-up (buffer/watermark); 0 = leave",
              FIELD(imu.iio.watermark));
    k.string("imu.iio.timestamp_clock", "current_timestamp_clock (monotonic: the daemon's clock); \"\" = leave",
             FIELD(imu.iio.timestamp_clock));
    k.integer("imu.iio.poll_timeout_ms", "ms", 1, 10000, "a read without data returns after this",
              FIELD(imu.iio.poll_timeout_ms));
    k.integer("imu.iio.expected_record_bytes", "bytes", 0, 4096,
              "refuse to start unless the scan record has this size; 0 = any", FIELD(imu.iio.expected_record_bytes));
    k.integer("imu.iio.read_chunk_records", "records", 1, 4096, "user-space read buffer per device",
              FIELD(imu.iio.read_chunk_records));
    k.string("imu.iio.trigger",
             "trigger/current_trigger: \"\" = the driver's data-ready trigger where needed (ADIS: <name>-dev<N>); "
             "\"none\" = leave; else a trigger name",
             FIELD(imu.iio.trigger));
    // [motor]
    k.choice("motor.backend",
             "table driver and encoders: simulator, step/dir drivers on GPIO lines, or a record log (replay.log)",
             FIELD(motor.backend));
    k.number("motor.rate_hz", "Hz", 10.0, 20000.0, "motor/encoder loop rate", FIELD(motor.rate_hz));
    k.number("motor.step_duration_s", "s", 0.5, 600.0, "duration of one 180 deg scheme step",
             FIELD(motor.step_duration_s));
    k.scheme("motor.scheme", "the rotary scheme: one token per 180 deg step, gimbal (z outer, y inner) and sense",
             FIELD(motor.scheme));
    k.number("motor.stall_threshold_deg", "deg", 0.01, 90.0, "encoder off the command by more than this ...",
             FIELD(motor.stall_threshold_deg));
    k.number("motor.stall_time_s", "s", 0.0, 60.0, "... for this long is a stall", FIELD(motor.stall_time_s));
    k.number("motor.stall_retry_s", "s", 0.1, 3600.0, "after a stall, try homing again after this",
             FIELD(motor.stall_retry_s));
    k.number("motor.home_rate_deg_s", "deg/s", 1.0, 720.0, "peak rate when homing and parking",
             FIELD(motor.home_rate_deg_s));
    k.number("motor.home_tolerance_deg", "deg", 0.001, 10.0, "parked when both encoders are this close to zero",
             FIELD(motor.home_tolerance_deg));
    k.number("motor.encoder_resolution_deg", "deg", 0.0, 1.0, "encoder quantisation (simulated encoders)",
             FIELD(motor.encoder_resolution_deg));
    k.number("motor.tracking_deg", "deg", 0.0, 10.0,
             "a real table is this close to its commanded profile (the simulated one: exactly)",
             FIELD(motor.tracking_deg));
    k.boolean("motor.follow_imu",
              "read the encoders just before each IMU sample (rate_hz a whole multiple of imu.rate_hz)",
              FIELD(motor.follow_imu));
    k.integer("motor.priority", "-", 0, 99, "SCHED_FIFO priority of the motor thread; 0 = ordinary",
              FIELD(motor.thread.priority));
    k.integer("motor.cpu", "-", -1, 1023, "CPU the motor thread is pinned to; -1 = any", FIELD(motor.thread.cpu));
    // [motor.gpiod] (motor.backend = "gpiod"; docs/hardware.md). Lines: offset ("17") or name.
    k.string("motor.gpiod.chip", "GPIO chip of the driver lines: name, /dev path, number or label",
             FIELD(motor.gpiod.chip));
    k.boolean("motor.gpiod.active_low", "step, dir and enable asserted = electrically low",
              FIELD(motor.gpiod.active_low));
    k.boolean("motor.gpiod.home_active_low", "home switches asserted = electrically low",
              FIELD(motor.gpiod.home_active_low));
    k.choice("motor.gpiod.home_bias", "home switches' pull, set with the line request (a switch to ground: pull-up)",
             FIELD(motor.gpiod.home_bias));
    k.number("motor.gpiod.steps_per_rev", "steps", 1.0, 100000.0, "motor full steps per motor revolution",
             FIELD(motor.gpiod.steps_per_rev));
    k.integer("motor.gpiod.microstepping", "-", 1, 256, "driver microsteps per full step",
              FIELD(motor.gpiod.microstepping));
    k.number("motor.gpiod.pulse_width_us", "us", 1.0, 10000.0,
             "step pulse high time, and the minimum low time after it", FIELD(motor.gpiod.pulse_width_us));
    k.number("motor.gpiod.dir_setup_us", "us", 0.0, 10000.0, "dir line stable before a step edge",
             FIELD(motor.gpiod.dir_setup_us));
    k.number("motor.gpiod.max_rate_deg_s", "deg/s", 1.0, 3600.0,
             "fastest table rate followed (pulse budget per motor period)", FIELD(motor.gpiod.max_rate_deg_s));
    k.string("motor.gpiod.outer.step", "outer (z) axis step line; required", FIELD(motor.gpiod.outer.step));
    k.string("motor.gpiod.outer.dir", "outer (z) axis direction line; required", FIELD(motor.gpiod.outer.dir));
    k.string("motor.gpiod.outer.enable", "outer (z) axis enable line; \"\" = not wired",
             FIELD(motor.gpiod.outer.enable));
    k.string("motor.gpiod.outer.home", "outer (z) axis home switch input; \"\" = none", FIELD(motor.gpiod.outer.home));
    k.number("motor.gpiod.outer.gear_ratio", "-", 0.001, 10000.0, "outer axis motor revolutions per table revolution",
             FIELD(motor.gpiod.outer.gear_ratio));
    k.boolean("motor.gpiod.outer.invert_direction", "outer axis: dir asserted turns the table negatively",
              FIELD(motor.gpiod.outer.invert_direction));
    k.string("motor.gpiod.inner.step", "inner (y) axis step line; required", FIELD(motor.gpiod.inner.step));
    k.string("motor.gpiod.inner.dir", "inner (y) axis direction line; required", FIELD(motor.gpiod.inner.dir));
    k.string("motor.gpiod.inner.enable", "inner (y) axis enable line; \"\" = not wired",
             FIELD(motor.gpiod.inner.enable));
    k.string("motor.gpiod.inner.home", "inner (y) axis home switch input; \"\" = none", FIELD(motor.gpiod.inner.home));
    k.number("motor.gpiod.inner.gear_ratio", "-", 0.001, 10000.0, "inner axis motor revolutions per table revolution",
             FIELD(motor.gpiod.inner.gear_ratio));
    k.boolean("motor.gpiod.inner.invert_direction", "inner axis: dir asserted turns the table negatively",
              FIELD(motor.gpiod.inner.invert_direction));
    // [motor.encoder] (motor.backend = "gpiod")
    k.choice("motor.encoder.kind", "table angles from: the step count, a Linux counter device, GPIO quadrature edges",
             FIELD(motor.encoder.kind));
    k.number("motor.encoder.counts_per_rev", "counts", 1.0, 1e9,
             "counts per table revolution after x4 decoding and gearing (counter, quadrature)",
             FIELD(motor.encoder.counts_per_rev));
    k.string("motor.encoder.chip", "GPIO chip of the quadrature lines; \"\" = motor.gpiod.chip",
             FIELD(motor.encoder.chip));
    k.path("motor.encoder.sysfs_root", "sysfs root; counters under <root>/bus/counter/devices",
           FIELD(motor.encoder.sysfs_root));
    k.string("motor.encoder.function", "written to countN/function (counter); \"\" = leave as is",
             FIELD(motor.encoder.function));
    k.choice("motor.encoder.bias", "A and B lines' pull, set with the line request (quadrature)",
             FIELD(motor.encoder.bias));
    k.integer("motor.encoder.ceiling", "counts", 0, 4294967295LL,
              "written to countN/ceiling when not 0 (counter): the highest count before it wraps to 0",
              FIELD(motor.encoder.ceiling));
    k.string("motor.encoder.outer.counter", "outer axis counter device (counter0) or sysfs path (counter)",
             FIELD(motor.encoder.outer.counter));
    k.string("motor.encoder.outer.a", "outer axis encoder A line (quadrature)", FIELD(motor.encoder.outer.a));
    k.string("motor.encoder.outer.b", "outer axis encoder B line (quadrature)", FIELD(motor.encoder.outer.b));
    k.number("motor.encoder.outer.offset_deg", "deg", -360.0, 360.0,
             "outer table angle at count 0 (counter, quadrature)", FIELD(motor.encoder.outer.offset_deg));
    k.integer("motor.encoder.outer.direction", "-", -1, 1,
              "+1: counts grow with the right-handed angle; -1: reversed (0 refused)",
              FIELD(motor.encoder.outer.direction));
    k.string("motor.encoder.inner.counter", "inner axis counter device (counter1) or sysfs path (counter)",
             FIELD(motor.encoder.inner.counter));
    k.string("motor.encoder.inner.a", "inner axis encoder A line (quadrature)", FIELD(motor.encoder.inner.a));
    k.string("motor.encoder.inner.b", "inner axis encoder B line (quadrature)", FIELD(motor.encoder.inner.b));
    k.number("motor.encoder.inner.offset_deg", "deg", -360.0, 360.0,
             "inner table angle at count 0 (counter, quadrature)", FIELD(motor.encoder.inner.offset_deg));
    k.integer("motor.encoder.inner.direction", "-", -1, 1,
              "+1: counts grow with the right-handed angle; -1: reversed (0 refused)",
              FIELD(motor.encoder.inner.direction));
    // [estimator]
    k.number("estimator.poll_rate_hz", "Hz", 10.0, 20000.0,
             "estimator passes without IMU samples (requests, stale check)", FIELD(estimator.poll_rate_hz));
    k.choice("estimator.filter",
             "paper: strapdown only, configured 1-sigma budget; ekf: gravity-aided Kalman filter, 1-sigma from its "
             "covariance (docs/estimator.md)",
             FIELD(estimator.nav.filter));
    k.choice("estimator.level_mode", "levelling over one rotation cycle (bias cancels) or with the table held",
             FIELD(estimator.level_mode));
    k.number("estimator.static_level_s", "s", 0.1, 3600.0, "levelling window in static mode",
             FIELD(estimator.static_level_s));
    k.choice("estimator.heading_source",
             "initial heading: none (unknown, 1-sigma 180 deg until set-heading), heading_deg, the simulator's "
             "truth (simulated rig only), or gyrocompass (north from the Earth rate while aligning at rest, "
             "docs/estimator.md sec. 8)",
             FIELD(estimator.heading_source), "\"sim\" on the simulated rig, else \"none\"");
    k.number("estimator.heading_deg", "deg", 0.0, 360.0, "initial heading, compass (heading_source = config)",
             FIELD(estimator.heading_deg));
    k.number("estimator.gyrocompass_budget_s", "s", 0.0, 86400.0,
             "heading_source = gyrocompass: align this long (> 0; whole rotation cycles best)",
             FIELD(estimator.nav.gyrocompass_budget_s));
    k.number("estimator.gyrocompass_target_sigma_deg", "deg", 0.0, 180.0,
             "heading_source = gyrocompass: stop at the first cycle end with a heading 1-sigma at most this; 0 = "
             "the whole budget",
             FIELD(estimator.nav.gyrocompass_target_sigma_deg));
    k.number("estimator.latitude_deg", "deg", -90.0, 90.0, "latitude (Earth rate)",
             FIELD(estimator.nav.ahrs.strapdown.latitude_deg));
    k.number("estimator.encoder_delay_s", "s", -1.0, 1.0, "encoder stamps late by this relative to the IMU's",
             FIELD(estimator.nav.encoder_delay_s));
    k.number("estimator.max_encoder_wait_s", "s", 0.0, 1.0,
             "hold an IMU sample at most this long for its encoder angles", FIELD(estimator.nav.max_encoder_wait_s));
    k.number("estimator.max_encoder_extrapolation_s", "s", 0.0, 1.0,
             "no hold when the newest encoder angle is this close: extrapolate",
             FIELD(estimator.nav.max_encoder_extrapolation_s));
    k.number("estimator.gap_factor", "-", 1.1, 1000.0, "an IMU interval above this many periods is a gap",
             FIELD(estimator.nav.gap_factor));
    k.number("estimator.clock_jump_tolerance_s", "s", 0.001, 60.0,
             "IMU vs encoder clock disagreement that is a clock jump", FIELD(estimator.nav.clock_jump_tolerance_s));
    k.number("estimator.max_encoder_interval_s", "s", 0.001, 10.0,
             "encoder samples further apart give no table angle between them (record table_unknown)",
             FIELD(estimator.nav.max_encoder_interval_s));
    k.number("estimator.max_bridge_s", "s", 0.0, 60.0,
             "longest IMU gap the attitude is carried across; longer: level again, heading unknown",
             FIELD(estimator.nav.max_bridge_s));
    k.number("estimator.vehicle_rate_bound_deg_s", "deg/s", 0.0, 360.0,
             "vehicle rate assumed at most in a bridged gap (the 1-sigma grows by it x gap)",
             FIELD(estimator.nav.vehicle_rate_bound_deg_s));
    k.number("estimator.heading_sigma_deg", "deg", 0.0, 180.0, "1-sigma of the heading source",
             FIELD(estimator.nav.heading_sigma_deg));
    k.number("estimator.gyro_noise_rad_s_rthz", "rad/s/sqrt(Hz)", 0.0, 1.0, "angle random walk for the 1-sigma model",
             FIELD(estimator.nav.gyro_noise_rad_s_rthz));
    k.number("estimator.accel_noise_m_s2_rthz", "m/s^2/sqrt(Hz)", 0.0, 10.0,
             "accelerometer noise for the levelling sigma", FIELD(estimator.nav.accel_noise_m_s2_rthz));
    k.number("estimator.accel_bias_m_s2", "m/s^2", 0.0, 10.0, "accelerometer bias for the static levelling sigma",
             FIELD(estimator.nav.accel_bias_m_s2));
    k.number("estimator.gyro_bias_rad_s", "rad/s", 0.0, 1.0, "gyro bias: sigma growth without rotation",
             FIELD(estimator.nav.gyro_bias_rad_s));
    k.number("estimator.rotation_residual_deg", "deg", 0.0, 180.0,
             "bounded error with rotation (scale factor, misalignment)", FIELD(estimator.nav.rotation_residual_deg));
    k.number("estimator.level_max_missing_fraction", "-", 0.0, 1.0,
             "a levelling window that lost more than this fraction of itself (gaps, table angles unknown) starts "
             "over; less grows its 1-sigma (docs/design.md sec. 8)",
             FIELD(estimator.nav.level_max_missing_fraction));
    // [estimator.ekf]: the filter's sensor specification, gates and start (docs/estimator.md)
    k.number("estimator.ekf.gyro_bias_drift_rad_s", "rad/s", 0.0, 1.0,
             "ekf: gyro bias instability, Gauss-Markov 1-sigma", FIELD(estimator.nav.ekf.gyro_bias_drift_rad_s));
    k.number("estimator.ekf.gyro_bias_tau_s", "s", 1.0, 1e6, "ekf: gyro bias correlation time",
             FIELD(estimator.nav.ekf.gyro_bias_tau_s));
    k.number("estimator.ekf.accel_bias_walk_m_s2_rts", "m/s^2/sqrt(s)", 0.0, 1.0, "ekf: accelerometer bias random walk",
             FIELD(estimator.nav.ekf.accel_bias_walk_m_s2_rts));
    k.number("estimator.ekf.scale_factor_sigma", "-", 0.0, 0.1, "ekf: gyro scale factor 1-sigma before any data",
             FIELD(estimator.nav.ekf.scale_factor_sigma));
    k.number("estimator.ekf.misalignment_sigma_rad", "rad", 0.0, 0.2, "ekf: gyro misalignment 1-sigma before any data",
             FIELD(estimator.nav.ekf.misalignment_sigma_rad));
    k.number("estimator.ekf.scale_misalignment_sigma_calibrated", "-", 0.0, 0.1,
             "ekf: scale factor and misalignment 1-sigma left after a gyro_cal fit",
             FIELD(estimator.nav.ekf.scale_misalignment_sigma_calibrated));
    k.number("estimator.ekf.update_interval_s", "s", 0.005, 10.0,
             "ekf: accelerometer residuals averaged this long per gravity update",
             FIELD(estimator.nav.ekf.update_interval_s));
    k.number("estimator.ekf.accel_floor_m_s2", "m/s^2", 1e-4, 10.0,
             "ekf: 1-sigma of specific force that is not gravity at rest (vibration, lever arms)",
             FIELD(estimator.nav.ekf.accel_floor_m_s2));
    k.number("estimator.ekf.norm_gate_m_s2", "m/s^2", 1e-3, 10.0,
             "ekf: no gravity update when the mean specific force's norm is further than this from g (the vehicle "
             "accelerates)",
             FIELD(estimator.nav.ekf.norm_gate_m_s2));
    k.number("estimator.ekf.norm_noise_gain", "-", 0.0, 100.0,
             "ekf: measurement noise grows by this x the distance of the specific force's norm from g",
             FIELD(estimator.nav.ekf.norm_noise_gain));
    k.number("estimator.ekf.turn_speed_m_s", "m/s", 0.0, 100.0,
             "ekf: 1-sigma of the vehicle's forward speed, a state for the centripetal acceleration of its turns",
             FIELD(estimator.nav.ekf.turn_speed_m_s));
    k.number("estimator.ekf.turn_speed_tau_s", "s", 1.0, 1e6,
             "ekf: correlation time of the forward speed (Gauss-Markov): how long a speed learnt in a turn is kept",
             FIELD(estimator.nav.ekf.turn_speed_tau_s));
    k.number("estimator.ekf.dynamics_tau_s", "s", 0.1, 3600.0,
             "ekf: decay time of the dynamics the innovations show (half a long wave period)",
             FIELD(estimator.nav.ekf.dynamics_tau_s));
    k.number("estimator.ekf.chi2_gate", "-", 1.0, 1000.0,
             "ekf: innovation chi-square gate, 3 degrees of freedom (16.27: 99.9 %)",
             FIELD(estimator.nav.ekf.chi2_gate));
    k.number("estimator.ekf.given_sigma_deg", "deg", 0.0, 180.0,
             "ekf: attitude 1-sigma at start when the attitude is given from outside",
             FIELD(estimator.nav.ekf.given_sigma_deg));
    k.number("estimator.ekf.levelled_sigma_min_deg", "deg", 0.0, 180.0,
             "ekf: tilt 1-sigma at the end of levelling no lower than this (docs/estimator.md sec. 4.5)",
             FIELD(estimator.nav.ekf.levelled_sigma_min_deg));
    k.number("estimator.ekf.rate_ref_min_dwell_s", "s", 0.0, 60.0,
             "ekf: a dwell this long at rest ends a rate reference over the table's turns; 0 = none "
             "(docs/estimator.md sec. 4.6)",
             FIELD(estimator.nav.ekf.rate_ref_min_dwell_s));
    k.number("estimator.ekf.rate_ref_table_still_deg_s", "deg/s", 0.0, 10.0,
             "ekf: the table dwells while both gimbals turn slower than this",
             FIELD(estimator.nav.ekf.rate_ref_table_still_deg_s));
    k.number("estimator.ekf.rate_ref_rest_gate_deg_s", "deg/s", 0.0, 10.0,
             "ekf: the vehicle rests when its attitude turned slower than this over a dwell",
             FIELD(estimator.nav.ekf.rate_ref_rest_gate_deg_s));
    k.number("estimator.ekf.rate_ref_creep_sigma_deg_s", "deg/s", 1e-6, 10.0,
             "ekf: 1-sigma of the vehicle's creep at its first rest",
             FIELD(estimator.nav.ekf.rate_ref_creep_sigma_deg_s));
    k.number("estimator.ekf.rate_ref_creep_walk_deg_s_rts", "deg/s/sqrt(s)", 0.0, 10.0,
             "ekf: random walk of the vehicle's creep while it rests",
             FIELD(estimator.nav.ekf.rate_ref_creep_walk_deg_s_rts));
    k.boolean("estimator.gyro_cal",
              "fit the gyro scale factor and misalignment online from the table's turns and remove them "
              "(docs/design.md sec. 9)",
              FIELD(estimator.nav.gyro_cal));
    k.integer("estimator.priority", "-", 0, 99, "SCHED_FIFO priority of the estimator thread; 0 = ordinary",
              FIELD(estimator.thread.priority));
    k.integer("estimator.cpu", "-", -1, 1023, "CPU the estimator thread is pinned to; -1 = any",
              FIELD(estimator.thread.cpu));
    k.string("estimator.calibration_file",
             "installation calibration (rotahrs calibrate); \"\" = <state_dir>/calibration.toml if it exists",
             FIELD(estimator.calibration_file));
    // [sim]
    k.number("sim.latitude_deg", "deg", -90.0, 90.0, "true latitude of the simulated rig", FIELD(sim.latitude_deg));
    k.number("sim.pitch_deg", "deg", -90.0, 90.0, "true vehicle pitch (static)", FIELD(sim.pitch_deg));
    k.number("sim.roll_deg", "deg", -180.0, 180.0, "true vehicle roll (static)", FIELD(sim.roll_deg));
    k.number("sim.heading_deg", "deg", 0.0, 360.0, "true vehicle heading, compass (static)", FIELD(sim.heading_deg));
    k.number("sim.gyro_bias_deg_h", "deg/h", 0.0, 3600.0, "constant gyro bias, all axes", FIELD(sim.gyro_bias_deg_h));
    k.number("sim.gyro_scale_factor_ppm", "ppm", 0.0, 1e5, "gyro scale-factor error, all axes",
             FIELD(sim.gyro_scale_factor_ppm));
    k.number("sim.gyro_misalignment_deg", "deg", 0.0, 10.0, "gyro misalignment, signs of docs/design.md sec. 6.2",
             FIELD(sim.gyro_misalignment_deg));
    k.number("sim.gyro_noise_deg_s_rthz", "deg/s/sqrt(Hz)", 0.0, 10.0, "gyro white noise",
             FIELD(sim.gyro_noise_deg_s_rthz));
    k.number("sim.accel_bias_mg", "mg", 0.0, 1000.0, "constant accelerometer bias, all axes", FIELD(sim.accel_bias_mg));
    k.number("sim.accel_noise_ug_rthz", "ug/sqrt(Hz)", 0.0, 1e5, "accelerometer white noise",
             FIELD(sim.accel_noise_ug_rthz));
    k.number("sim.encoder_delay_s", "s", 0.0, 1.0, "simulated encoders report the angle this much late",
             FIELD(sim.encoder_delay_s));
    k.number("sim.imu_clock_ppm", "ppm", -1000.0, 1000.0,
             "simulated IMU clock against CLOCK_MONOTONIC: samples this much more often than imu.rate_hz",
             FIELD(sim.imu_clock_ppm));
    k.integer("sim.seed", "-", 0, std::numeric_limits<std::int64_t>::max(), "random seed of the error models",
              FIELD(sim.seed));
    k.number("sim.install_pitch_deg", "deg", -10.0, 10.0, "true installation error C_b_r, 3-1-2 pitch",
             FIELD(sim.install_pitch_deg));
    k.number("sim.install_roll_deg", "deg", -10.0, 10.0, "true installation error C_b_r, 3-1-2 roll",
             FIELD(sim.install_roll_deg));
    k.number("sim.install_yaw_deg", "deg", -10.0, 10.0, "true installation error C_b_r, 3-1-2 yaw",
             FIELD(sim.install_yaw_deg));
    // [calibration]
    k.number("calibration.settle_s", "s", 0.0, 600.0, "still time after each calibration move before averaging",
             FIELD(calibration.settle_s));
    k.number("calibration.dwell_s", "s", 2.0, 3600.0, "averaging window per calibration direction",
             FIELD(calibration.dwell_s));
    k.number("calibration.peak_rate_deg_s", "deg/s", 1.0, 720.0, "peak table rate of the calibration moves",
             FIELD(calibration.peak_rate_deg_s));
    // [outputs]
    k.string("outputs.shm_name", "shared-memory snapshot name (shm_open, no '/'); \"\" = no snapshot",
             FIELD(outputs.shm_name), check_shm_name, "1..200 printable, no '/' or blank; \"\"");
    k.integer("outputs.shm_mode", "-", 0, 0777, "snapshot permissions, exactly (write 0o640 in TOML)",
              FIELD(outputs.shm_mode));
    k.string("outputs.shm_group", "snapshot group owner by name; \"\" = the daemon's group", FIELD(outputs.shm_group));
    k.boolean("outputs.dds_enabled", "publish on DDS and take commands", FIELD(outputs.dds_enabled));
    k.integer("outputs.dds_domain", "-", -1, 232, "DDS domain id; -1 = the Cyclone configuration's",
              FIELD(outputs.dds_domain));
    k.string("outputs.dds_config",
             "Cyclone DDS XML file (e.g. DIR/daemon.xml of rotahrs security init); \"\" = CYCLONEDDS_URI",
             FIELD(outputs.dds_config));
    k.string("outputs.command_clients",
             "client_ids allowed to command, comma-separated; \"\" = any (weak: ids are self-declared)",
             FIELD(outputs.command_clients));
    k.string("outputs.ros_imu_topic", "ROS 2 name of the sensor_msgs/Imu topic (rt/... on the wire)",
             FIELD(outputs.ros_imu_topic));
    k.string("outputs.imu_frame_id", "header.frame_id of the Imu messages", FIELD(outputs.imu_frame_id));
    k.number("outputs.attitude_rate_hz", "Hz", 0.1, 1000.0, "rotahrs/attitude and ROS Imu rate (at most the IMU rate)",
             FIELD(outputs.attitude_rate_hz));
    k.number("outputs.imu_raw_rate_hz", "Hz", 0.0, 1000.0, "rotahrs/imu_raw rate; 0 = off",
             FIELD(outputs.imu_raw_rate_hz));
    k.number("outputs.status_rate_hz", "Hz", 0.1, 100.0, "rotahrs/status rate, besides on every change",
             FIELD(outputs.status_rate_hz));
    k.boolean("outputs.ros_diagnostics", "diagnostic_msgs/DiagnosticArray on rt/diagnostics (ROS /diagnostics), 1 Hz",
              FIELD(outputs.ros_diagnostics));
    // [nmea] (docs/nmea.md)
    k.string("nmea.talker", "talker ID of the HDT and ROT sentences", FIELD(nmea.talker), check_talker,
             "two letters A-Z");
    k.number("nmea.rate_hz", "Hz", 1.0, 50.0, "NMEA epochs (PASHR, HDT, ROT) per second", FIELD(nmea.rate_hz));
    k.string("nmea.udp_address", "NMEA over UDP to this peer; \"\" = off", FIELD(nmea.udp_address), check_udp_address,
             "\"a.b.c.d:port\" (IPv4 unicast); \"\"");
    k.string("nmea.serial_device", "NMEA to this serial device (termios, 8N1, raw); \"\" = off",
             FIELD(nmea.serial_device));
    k.integer("nmea.serial_baud", "baud", 4800, 921600,
              "serial line rate: 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800 or 921600",
              FIELD(nmea.serial_baud));
    // [record]
    k.boolean("record.enabled", "record what the estimator consumes and produces (rotahrs replay)",
              FIELD(record.enabled));
    k.string("record.prefix", "log files <prefix>-<UTC time>.NNNNNN.rlog; \"\" = <state_dir>/rotahrsd",
             FIELD(record.prefix));
    k.integer("record.max_file_bytes", "bytes", 4096, std::int64_t{1} << 40,
              "rotate to the next file before one would exceed this", FIELD(record.max_file_bytes));
    k.integer("record.ring_capacity", "records", 8, 1 << 22,
              "estimator -> recorder ring; full: records dropped, counted, marked", FIELD(record.ring_capacity));
    // [replay]
    k.string("replay.log", "record log for the replay backends: a prefix or one .rlog file", FIELD(replay.log));
    // [fault]
    k.number("fault.stall_at_s", "s", -1.0, 1e9, "inject a table stall at this time from start; -1 = off",
             FIELD(fault.stall_at_s));
    k.number("fault.stall_for_s", "s", 0.0, 1e9, "stall duration", FIELD(fault.stall_for_s));
    k.number("fault.imu_gap_at_s", "s", -1.0, 1e9, "inject an IMU gap at this time; -1 = off",
             FIELD(fault.imu_gap_at_s));
    k.number("fault.imu_gap_for_s", "s", 0.0, 1e9, "gap duration", FIELD(fault.imu_gap_for_s));
    k.number("fault.bad_samples_at_s", "s", -1.0, 1e9, "inject bad IMU samples from this time; -1 = off",
             FIELD(fault.bad_samples_at_s));
    k.integer("fault.bad_samples_count", "samples", 0, 1 << 30, "how many (NaN, out of range, saturated in turn)",
              FIELD(fault.bad_samples_count));
    k.number("fault.clock_jump_at_s", "s", -1.0, 1e9, "IMU timestamps jump at this time; -1 = off",
             FIELD(fault.clock_jump_at_s));
    k.number("fault.clock_jump_s", "s", -1e6, 1e6, "size of the jump", FIELD(fault.clock_jump_s));
    return k;
  }();
  return t;
}
#undef FIELD

// The keys the file gives, with where: for the checks across keys.
using GivenKeys = std::map<std::string, std::string>;  // key -> "file:line"

// The sections of the key table: every proper prefix of a key ("motor", "motor.gpiod", ...).
const std::set<std::string>& sections() {
  static const std::set<std::string> s = [] {
    std::set<std::string> out;
    for (const auto& [key, k] : table().keys())
      for (std::size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', dot + 1))
        out.insert(key.substr(0, dot));
    return out;
  }();
  return s;
}

// Every leaf must be a known key; every table, even an empty one, a known section.
void read_tree(const toml::table& t, const std::string& prefix, DaemonConfig& cfg, GivenKeys& given) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = node.as_table()) {
      if (!sections().contains(key))
        throw ConfigError(where_of(cfg.source, node) + ": section [" + key +
                          "]: unknown section (see rotahrsd --list-keys)");
      read_tree(*sub, key, cfg, given);
      continue;
    }
    const std::string where = where_of(cfg.source, node);
    const auto it = table().keys().find(key);
    if (it == table().keys().end()) fail(where, key, "unknown key (see rotahrsd --list-keys)");
    it->second.read(cfg, node, where);
    given[key] = where;
  }
}

// Keys about the simulated rig only. On hardware or a replay they would be
// silently ignored (the [sim] errors) or, worse, taken as real (the
// simulator's heading as the vehicle's): refused, so a file cannot lie.
void check_sim_only(DaemonConfig& c, const GivenKeys& given) {
  const bool sim = simulated_rig(c);
  const auto heading = given.find("estimator.heading_source");
  if (heading == given.end()) c.estimator.heading_source = sim ? HeadingSource::kSim : HeadingSource::kNone;
  if (sim) return;
  std::ostringstream backends;  // not operator+: GCC 12 -Wrestrict (see range_text)
  backends << "imu.backend = \"" << to_string(c.imu.backend) << "\", motor.backend = \"" << to_string(c.motor.backend)
           << '"';
  if (heading != given.end() && c.estimator.heading_source == HeadingSource::kSim)
    fail(heading->second, heading->first,
         "\"sim\" (the simulator's truth) is for the simulated rig only, refused with " + backends.str() +
             "; use \"config\" (estimator.heading_deg) or \"none\" (unknown until set-heading)");
  for (const auto& [key, where] : given)
    if (key.starts_with("sim."))
      fail(where, key, "a [sim] key is for the simulated rig only, refused with " + backends.str() + "; remove it");
}

// Relations between keys that single ranges cannot say.
void check_relations(const DaemonConfig& c, const GivenKeys& given) {
  auto bad = [&](const std::string& key, const std::string& what) {
    const auto it = given.find(key);
    fail(it != given.end() ? it->second : c.source, key, what);
  };
  if (c.motor.rate_hz < c.imu.rate_hz)
    bad("motor.rate_hz", "must be >= imu.rate_hz (encoder angles bracket every IMU sample)");
  if (c.estimator.poll_rate_hz < c.imu.rate_hz) bad("estimator.poll_rate_hz", "must be >= imu.rate_hz");
  if (c.estimator.heading_source == HeadingSource::kGyrocompass) {
    // The estimator's own refusals, named by the key that causes them.
    const NavigatorSettings& n = c.estimator.nav;
    if (const char* why = gyrocompass_refusal(n.ahrs.strapdown.latitude_deg, 1.0)) bad("estimator.latitude_deg", why);
    if (const char* why = gyrocompass_refusal(n.ahrs.strapdown.latitude_deg, n.gyrocompass_budget_s))
      bad("estimator.gyrocompass_budget_s", why);
    if (c.estimator.level_mode != LevelMode::kCycle)
      bad("estimator.level_mode",
          "must be \"cycle\" with heading_source = \"gyrocompass\": the table's rotation separates the gyro bias "
          "from the Earth rate");
  }
  if ((c.imu.backend == ImuBackend::kReplay || c.motor.backend == MotorBackend::kReplay) && c.replay.log.empty())
    bad("replay.log", "must name a record log when imu.backend or motor.backend is \"replay\"");
  if (c.imu.stale_timeout_s <= 2.0 / c.imu.rate_hz) bad("imu.stale_timeout_s", "must exceed two IMU periods");
  if ((c.outputs.shm_mode & 022) != 0)
    bad("outputs.shm_mode",
        "must not let the group or others write: every reader refuses such a segment as "
        "forgeable (docs/security.md); e.g. 0o640");
  if (std::find(kNmeaBaudRates.begin(), kNmeaBaudRates.end(), c.nmea.serial_baud) == kNmeaBaudRates.end())
    bad("nmea.serial_baud", "must be one of 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, got " +
                                std::to_string(c.nmea.serial_baud));
  // A serial line carries baud / 10 bytes/s (8N1): the epochs must fit, or
  // most of them would be dropped at the full tty buffer.
  if (!c.nmea.serial_device.empty() &&
      c.nmea.rate_hz * static_cast<double>(kNmeaSerialEpochBytes) * 10.0 > c.nmea.serial_baud)
    bad("nmea.rate_hz", "too high for nmea.serial_baud " + std::to_string(c.nmea.serial_baud) + ": at most " +
                            number_text(c.nmea.serial_baud / (10.0 * kNmeaSerialEpochBytes)) + " Hz (" +
                            std::to_string(kNmeaSerialEpochBytes) + " bytes per epoch)");
  // Parking: the turn in progress ends first (one step at most), then 180 deg at the homing rate.
  const double park_s = c.motor.step_duration_s + 2.0 * kPi / (c.motor.home_rate_deg_s * kDegToRad);
  if (park_s > c.daemon.shutdown_bound_s - 1.0)
    bad("daemon.shutdown_bound_s",
        "too short to finish a turn and park from 180 deg at motor.step_duration_s and motor.home_rate_deg_s (needs "
        "> " +
            number_text(park_s + 1.0) + " s)");
}

// Before the TOML parser (recursive: a key of 40,000 dotted parts overflows
// its stack): the text's size, and the depth of its keys and values. Depth:
// dotted-key parts ('.' outside strings and comments, counted from the last
// '=', ',', bracket, brace or line end; a float's point counts too, harmless)
// and open brackets and braces. Strings are skipped; the parser checks them.
void check_bounds(const std::string& text, const std::string& source) {
  if (text.size() > kMaxConfigBytes)
    throw ConfigError(source + ": " + std::to_string(text.size()) + " bytes, more than the " +
                      std::to_string(kMaxConfigBytes) + " a configuration may have");
  int line = 1, open = 0, dots = 0;
  auto too_deep = [&](const char* what) {
    throw ConfigError(source + ":" + std::to_string(line) + ": " + what + " deeper than " +
                      std::to_string(kMaxConfigDepth) + " levels; not a rotahrsd configuration");
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"' || c == '\'') {  // a string: to its closing quote (three for a multi-line one)
      const bool triple = i + 2 < text.size() && text[i + 1] == c && text[i + 2] == c;
      std::size_t j = i + (triple ? 3 : 1);
      for (; j < text.size(); ++j) {
        const char d = text[j];
        if (d == '\\' && c == '"') {  // an escape in a basic string
          if (++j < text.size() && text[j] == '\n') ++line;
          continue;
        }
        if (d == '\n') {
          if (!triple) break;  // unterminated: the parser says so
          ++line;
          continue;
        }
        if (d == c && (!triple || text.compare(j, 3, std::string(3, c)) == 0)) {
          j += triple ? 2 : 0;
          break;
        }
      }
      i = j < text.size() && text[j] == '\n' ? j - 1 : j;  // a newline is counted below
      continue;
    }
    switch (c) {
      case '#':
        while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
        break;
      case '\n':
        ++line;
        dots = 0;
        break;
      case '.':
        if (++dots >= kMaxConfigDepth) too_deep("a dotted key");
        break;
      case '[':
      case '{':
        if (++open > kMaxConfigDepth) too_deep("arrays or inline tables nested");
        dots = 0;
        break;
      case ']':
      case '}':
        open = std::max(0, open - 1);
        dots = 0;
        break;
      case '=':
      case ',':
        dots = 0;
        break;
      default:
        break;
    }
  }
}

DaemonConfig parse_text(const std::string& text, const std::string& source, bool require_content) {
  check_bounds(text, source);
  DaemonConfig cfg;
  cfg.source = source;
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(source + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  if (require_content && root.empty())
    throw ConfigError(source +
                      ": no keys or sections (an empty file); give at least one key, or no --config for the "
                      "built-in simulated rig");
  GivenKeys given;
  read_tree(root, "", cfg, given);
  check_sim_only(cfg, given);
  check_relations(cfg, given);
  return cfg;
}

// At most kMaxConfigBytes + 1 bytes of the file: a device (/dev/zero) or a
// huge file is refused without reading it all.
std::string read_bounded(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) throw ConfigError(path + ": cannot read the file: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat sb {};
  if (::fstat(fd, &sb) != 0) throw ConfigError(path + ": cannot read the file: " + std::strerror(errno));
  if (S_ISDIR(sb.st_mode)) throw ConfigError(path + ": is a directory, not a configuration file");
  if (!S_ISREG(sb.st_mode) && !S_ISFIFO(sb.st_mode) && !S_ISCHR(sb.st_mode))
    throw ConfigError(path + ": not a regular file");
  if (S_ISFIFO(sb.st_mode) || S_ISCHR(sb.st_mode)) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  std::string text;
  char buf[65536];
  while (text.size() <= kMaxConfigBytes) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw ConfigError(path + ": cannot read the file: " + std::strerror(errno));
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  if (text.size() > kMaxConfigBytes)
    throw ConfigError(path + ": more than " + std::to_string(kMaxConfigBytes) +
                      " bytes; not a configuration file (a configuration is a few KiB)");
  return text;
}

}  // namespace

DaemonConfig parse_config(const std::string& text, const std::string& source) {
  return parse_text(text, source, false);
}

DaemonConfig load_config(const std::string& path) { return parse_text(read_bounded(path), path, true); }

std::vector<KeyDoc> config_keys() {
  std::vector<KeyDoc> out;
  for (const auto& k : table().order()) out.push_back(table().keys().at(k).doc);
  return out;
}

}  // namespace rotahrs::daemon
