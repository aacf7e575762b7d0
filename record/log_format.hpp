#pragma once
// The binary record log: everything the estimator consumes (IMU and encoder
// samples, commands, state changes) and what it produced (estimates), so a
// replay can be checked against the live run bit for bit.
//
// File:   header (32 bytes), then records back to back.
//   header: magic "ROTAHRSL" | u16 version | u16 header_bytes | u32 file_index
//           | u32 flags | i64 created_unix_ns | u32 crc32 (of the 28 bytes before)
// Record: u32 sync "REC1" | u16 type | u16 payload_bytes | i64 t_ns | payload
//         | u32 crc32 (of type .. payload: everything but sync and crc)
// All little-endian; doubles as their IEEE-754 bit patterns. Fields are
// written one by one (no struct memcpy) so the format does not depend on the
// compiler's padding or the host's byte order. The sync word lets a reader
// find the next record after corruption.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>

#include "core/frames.hpp"
#include "core/samples.hpp"
#include "estimator/navigator.hpp"

namespace rotahrs::record {

inline constexpr std::array<std::uint8_t, 8> kFileMagic = {'R', 'O', 'T', 'A', 'H', 'R', 'S', 'L'};
// 2: every record's payload generated from its field list (all NavOutput
// fields, flags as bytes, gyro calibration settings and counters, table status
// per pass). 3: the Kalman filter's settings, flags, counters and bias
// estimates. 4: the heading source and gyrocompass settings, and the
// filter's levelled tilt floor (EkfSettings). 5: the encoder resolution in
// NavigatorSettings. 6: the levelling's lost-time allowance
// (NavigatorSettings) and its restarts (NavCounters); the gyrocompass
// nav-request. 7: max_encoder_extrapolation_s in NavigatorSettings. 8: the
// filter's rate-reference settings (EkfSettings) and counters (NavCounters).
// 9: the table's top acceleration (NavigatorSettings). 10: the
// gyrocompassing flag (NavFlags). 11: the forward speed's correlation time
// (EkfSettings). 12: the commanded table segment per pass (TableStatus) and
// the table's tracking of it (NavigatorSettings).
// Older logs are refused with their version named.
inline constexpr std::uint16_t kFormatVersion = 12;
inline constexpr std::size_t kFileHeaderBytes = 32;
inline constexpr std::array<std::uint8_t, 4> kRecordSync = {'R', 'E', 'C', '1'};
inline constexpr std::size_t kRecordHeaderBytes = 16;
inline constexpr std::size_t kRecordCrcBytes = 4;
inline constexpr std::size_t kMaxPayloadBytes = 1024;
inline constexpr std::size_t kMaxRecordBytes = kRecordHeaderBytes + kMaxPayloadBytes + kRecordCrcBytes;
inline constexpr std::size_t kMaxTextBytes = 512;  // command arguments, state-change reasons

enum class RecordType : std::uint16_t {
  kImu = 1,
  kEncoder = 2,
  kCommand = 3,
  kStateChange = 4,
  kEstimate = 5,
  // Added for the daemon's record/replay (readers of the first types skip these):
  kEstimatorStep = 6,  // one pass of the estimator loop begins (estimator/estimator_step.hpp)
  kNavSettings = 7,    // the NavigatorSettings the estimator runs with
  kNavOutput = 8,      // a complete Navigator output record
  kNavRequest = 9,     // a command applied to the Navigator between passes (heading, installation)
};

struct FileHeader {
  std::uint16_t version = kFormatVersion;
  std::uint32_t file_index = 0;  // position in a rotated set: 0, 1, ...
  std::uint32_t flags = 0;
  std::int64_t created_unix_ns = 0;
};

// Every record below has one field list (for_each_field): its payload size,
// encoding, decoding and bit-exact comparison all come from that list; the
// t_ns field travels in the record header, not in the payload.
struct CommandRecord {
  std::int64_t t_ns = 0;
  std::uint16_t code = 0;  // the daemon's command code
  std::string argument;    // at most kMaxTextBytes (longer is cut)
  bool operator==(const CommandRecord&) const = default;
};
template <FieldsOf<CommandRecord> T, typename F>
void for_each_field(T& r, F&& f) {
  auto& [t_ns, code, argument] = r;
  f("t_ns", t_ns), f("code", code), f("argument", argument);
}

struct StateChangeRecord {
  std::int64_t t_ns = 0;
  std::uint16_t from_state = 0;  // the daemon's state codes
  std::uint16_t to_state = 0;
  std::string reason;  // at most kMaxTextBytes (longer is cut)
  bool operator==(const StateChangeRecord&) const = default;
};
template <FieldsOf<StateChangeRecord> T, typename F>
void for_each_field(T& r, F&& f) {
  auto& [t_ns, from_state, to_state, reason] = r;
  f("t_ns", t_ns), f("from_state", from_state), f("to_state", to_state), f("reason", reason);
}

struct EstimateRecord {
  std::int64_t t_ns = 0;
  Quat q_b_n = Quat::Identity();  // IMU attitude
  TableAngles table;              // table angles used for the vehicle attitude, rad
  Attitude vehicle;               // vehicle pitch, roll, heading, deg
};
template <FieldsOf<EstimateRecord> T, typename F>
void for_each_field(T& r, F&& f) {
  auto& [t_ns, q_b_n, table, vehicle] = r;
  f("t_ns", t_ns), f("q_b_n", q_b_n), f("table", table), f("vehicle", vehicle);
}

// The estimator thread starts a pass: the samples that follow (encoders, then
// IMU) were consumed in this pass, after set_table_status(table).
struct EstimatorStepRecord {
  std::int64_t t_ns = 0;  // loop wake-up time, CLOCK_MONOTONIC ns
  TableStatus table;
};
template <FieldsOf<EstimatorStepRecord> T, typename F>
void for_each_field(T& r, F&& f) {
  auto& [t_ns, table] = r;
  f("t_ns", t_ns), f("table", table);
}

// A command that changed the Navigator between two passes: replay applies
// it at the same place, so a run with commands still replays bit for bit.
struct NavRequestRecord {
  enum class Kind : std::uint8_t { kSetHeading = 0, kSetInstallation = 1, kGyrocompass = 2 };
  std::int64_t t_ns = 0;
  Kind kind = Kind::kSetHeading;
  double heading_deg = 0.0;       // kSetHeading: compass, deg
  std::array<double, 9> C_b_r{};  // kSetInstallation: row-major
};
constexpr std::uint8_t enum_count(NavRequestRecord::Kind) { return 3; }  // values, for decoders
template <FieldsOf<NavRequestRecord> T, typename F>
void for_each_field(T& r, F&& f) {
  auto& [t_ns, kind, heading_deg, C_b_r] = r;
  f("t_ns", t_ns), f("kind", kind), f("heading_deg", heading_deg), f("C_b_r", C_b_r);
}
// NavRequestRecord::C_b_r's layout, both ways.
inline std::array<double, 9> to_row_major(const Mat3& m) {
  std::array<double, 9> a{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[static_cast<std::size_t>(3 * i + j)] = m(i, j);
  return a;
}

inline Mat3 from_row_major(const std::array<double, 9>& a) {
  Mat3 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = a[static_cast<std::size_t>(3 * i + j)];
  return m;
}

// The Navigator's settings, field by field: a replay needs no config file.
struct NavSettingsRecord {
  std::int64_t t_ns = 0;
  NavigatorSettings settings;
};
template <FieldsOf<NavSettingsRecord> T, typename F>
void for_each_field(T& r, F&& f) {
  auto& [t_ns, settings] = r;
  f("t_ns", t_ns), f("settings", settings);
}
// Values in a NavSettingsRecord payload (its first u16); a record with
// another count comes from a build with other settings (replay it with
// --config).
std::uint16_t nav_settings_values();

using Record = std::variant<ImuSample, EncoderSample, CommandRecord, StateChangeRecord, EstimateRecord,
                            EstimatorStepRecord, NavSettingsRecord, NavOutput, NavRequestRecord>;

std::int64_t record_time_ns(const Record& r);
RecordType record_type(const Record& r);
const char* record_type_name(std::uint16_t type);

// Bit-exact equality (NaN equals NaN with the same bits): what "replay gives
// the same estimates" means.
bool bitwise_equal(const Record& a, const Record& b);

std::uint32_t crc32(std::span<const std::uint8_t> bytes);

void encode_file_header(const FileHeader& h, std::span<std::uint8_t, kFileHeaderBytes> out);
// nullopt + why on bad magic, CRC or another format version (why then
// starts "format version").
std::optional<FileHeader> decode_file_header(std::span<const std::uint8_t> in, std::string& why);

// Encoded size of r (header, payload and CRC).
std::size_t encoded_size(const Record& r);
// Writes r to out; returns the bytes written, or 0 if out is too small.
// Allocation-free, so a real-time thread could encode into a ring slot.
std::size_t encode_record(const Record& r, std::span<std::uint8_t> out);
// The record from a type, time and payload whose CRC already checked out;
// nullopt + why when the payload does not fit the type.
std::optional<Record> decode_payload(std::uint16_t type, std::int64_t t_ns, std::span<const std::uint8_t> payload,
                                     std::string& why);

}  // namespace rotahrs::record
