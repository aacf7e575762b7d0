#include "record/log_format.hpp"

#include <algorithm>
#include <bit>
#include <boost/crc.hpp>
#include <cstring>
#include <iterator>
#include <type_traits>

namespace rotahrs::record {
namespace {

// Little-endian field writer over a span that the caller sized.
class Out {
 public:
  explicit Out(std::span<std::uint8_t> b) : b_(b) {}
  void u8(std::uint8_t v) { b_[p_++] = v; }
  void u16(std::uint16_t v) {
    for (int i = 0; i < 2; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void bytes(std::span<const std::uint8_t> v) {
    std::copy(v.begin(), v.end(), b_.begin() + static_cast<std::ptrdiff_t>(p_));
    p_ += v.size();
  }
  void text(const std::string& s) {
    const std::size_t n = std::min(s.size(), kMaxTextBytes);
    u16(static_cast<std::uint16_t>(n));
    bytes({reinterpret_cast<const std::uint8_t*>(s.data()), n});
  }
  std::size_t pos() const { return p_; }

 private:
  std::span<std::uint8_t> b_;
  std::size_t p_ = 0;
};

// Little-endian reader; every read checks the bounds and sets ok=false
// instead of reading past the end.
class In {
 public:
  explicit In(std::span<const std::uint8_t> b) : b_(b) {}
  bool ok() const { return ok_; }
  bool done() const { return ok_ && p_ == b_.size(); }
  std::uint64_t le(int n) {
    if (!ok_ || b_.size() - p_ < static_cast<std::size_t>(n)) {
      ok_ = false;
      return 0;
    }
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= std::uint64_t{b_[p_ + static_cast<std::size_t>(i)]} << (8 * i);
    p_ += static_cast<std::size_t>(n);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::int64_t i64() { return static_cast<std::int64_t>(le(8)); }
  double f64() { return std::bit_cast<double>(le(8)); }
  std::string text() {
    const std::size_t n = u16();
    if (!ok_ || n > kMaxTextBytes || b_.size() - p_ < n) {
      ok_ = false;
      return {};
    }
    std::string s(reinterpret_cast<const char*>(b_.data() + p_), n);
    p_ += n;
    return s;
  }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t p_ = 0;
  bool ok_ = true;
};

constexpr std::size_t kNavOutputDoubles = 18, kNavOutputCounters = 10;

// The NavigatorSettings values in payload order; bools as 0.0 / 1.0. Shared
// by the encoder and the decoder so the two cannot disagree.
template <typename S, typename F>
void for_each_setting(S& n, F&& f) {
  f(n.imu_rate_hz), f(n.gyro_range_rad_s), f(n.accel_range_m_s2), f(n.saturation_fraction);
  f(n.encoder_delay_s), f(n.max_encoder_wait_s), f(n.gap_factor), f(n.clock_jump_tolerance_s);
  f(n.level_window_s), f(n.level_whole_cycles), f(n.heading_deg), f(n.heading_sigma_deg);
  f(n.gyro_noise_rad_s_rthz), f(n.accel_noise_m_s2_rthz), f(n.accel_bias_m_s2), f(n.gyro_bias_rad_s);
  f(n.rotation_residual_deg), f(n.ahrs.strapdown.latitude_deg), f(n.ahrs.strapdown.coning_correction);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) f(n.ahrs.C_b_r(i, j));
}

template <typename O, typename F>
void for_each_output_double(O& o, F&& f) {
  for (auto& v : o.q_d_n) f(v);
  f(o.pitch_deg), f(o.roll_deg), f(o.heading_deg);
  for (auto& v : o.sigma_deg) f(v);
  for (auto& v : o.w_nd_d_rad_s) f(v);
  for (auto& v : o.f_d_m_s2) f(v);
  f(o.table.outer_z_rad), f(o.table.inner_y_rad);
}

template <typename C, typename F>
void for_each_counter(C& c, F&& f) {
  f(c.imu_accepted), f(c.rejected_nonfinite), f(c.rejected_out_of_range), f(c.rejected_saturated);
  f(c.rejected_non_monotonic), f(c.gaps), f(c.clock_jumps), f(c.encoder_extrapolated), f(c.encoder_rejected);
  f(c.pending_overflow);
}

template <typename Fl, typename F>
void for_each_flag(Fl& fl, F&& f) {
  f(fl.aligned), f(fl.rotation_active), f(fl.imu_gap), f(fl.clock_jump), f(fl.encoder_extrapolated),
      f(fl.sample_rejected);
}

std::size_t payload_size(const Record& r) {
  struct V {
    std::size_t operator()(const ImuSample&) const { return 7 * 8; }
    std::size_t operator()(const EncoderSample&) const { return 2 * 8; }
    std::size_t operator()(const CommandRecord& c) const { return 2 + 2 + std::min(c.argument.size(), kMaxTextBytes); }
    std::size_t operator()(const StateChangeRecord& s) const {
      return 4 + 2 + std::min(s.reason.size(), kMaxTextBytes);
    }
    std::size_t operator()(const EstimateRecord&) const { return 9 * 8; }
    std::size_t operator()(const EstimatorStepRecord&) const { return 1; }
    std::size_t operator()(const NavSettingsRecord&) const { return 2 + kNavSettingsFields * 8; }
    std::size_t operator()(const NavOutput&) const { return kNavOutputDoubles * 8 + 2 + kNavOutputCounters * 8; }
    std::size_t operator()(const NavRequestRecord&) const { return 1 + 10 * 8; }
  };
  return std::visit(V{}, r);
}

void encode_payload(const Record& r, Out& o) {
  struct V {
    Out& o;
    void operator()(const ImuSample& s) const {
      for (int i = 0; i < 3; ++i) o.f64(s.gyro_rad_s[i]);
      for (int i = 0; i < 3; ++i) o.f64(s.accel_m_s2[i]);
      o.f64(s.temperature_degC);
    }
    void operator()(const EncoderSample& s) const {
      o.f64(s.angles.outer_z_rad);
      o.f64(s.angles.inner_y_rad);
    }
    void operator()(const CommandRecord& c) const {
      o.u16(c.code);
      o.text(c.argument);
    }
    void operator()(const StateChangeRecord& s) const {
      o.u16(s.from_state);
      o.u16(s.to_state);
      o.text(s.reason);
    }
    void operator()(const EstimateRecord& e) const {
      o.f64(e.q_b_n.w());
      o.f64(e.q_b_n.x());
      o.f64(e.q_b_n.y());
      o.f64(e.q_b_n.z());
      o.f64(e.table.outer_z_rad);
      o.f64(e.table.inner_y_rad);
      o.f64(e.vehicle.pitch_deg);
      o.f64(e.vehicle.roll_deg);
      o.f64(e.vehicle.heading_deg);
    }
    void operator()(const EstimatorStepRecord& s) const { o.u8(s.rotation_active ? 1 : 0); }
    void operator()(const NavSettingsRecord& s) const {
      o.u16(kNavSettingsFields);
      const auto put = [this](const auto& v) { o.f64(static_cast<double>(v)); };
      for_each_setting(s.settings, put);
    }
    void operator()(const NavOutput& n) const {
      for_each_output_double(n, [this](double v) { o.f64(v); });
      o.u8(static_cast<std::uint8_t>(n.state));
      std::uint8_t bits = 0, bit = 0;
      for_each_flag(n.flags, [&](bool v) { bits = static_cast<std::uint8_t>(bits | (v ? 1u << bit : 0u)), ++bit; });
      o.u8(bits);
      for_each_counter(n.counters, [this](std::uint64_t v) { o.u64(v); });
    }
    void operator()(const NavRequestRecord& q) const {
      o.u8(static_cast<std::uint8_t>(q.kind));
      o.f64(q.heading_deg);
      for (double v : q.C_b_r) o.f64(v);
    }
  };
  std::visit(V{o}, r);
}

}  // namespace

std::int64_t record_time_ns(const Record& r) {
  return std::visit([](const auto& v) { return v.t_ns; }, r);
}

RecordType record_type(const Record& r) {
  constexpr RecordType kByIndex[] = {RecordType::kImu,         RecordType::kEncoder,   RecordType::kCommand,
                                     RecordType::kStateChange, RecordType::kEstimate,  RecordType::kEstimatorStep,
                                     RecordType::kNavSettings, RecordType::kNavOutput, RecordType::kNavRequest};
  static_assert(std::size(kByIndex) == std::variant_size_v<Record>);
  return kByIndex[r.index()];
}

const char* record_type_name(std::uint16_t type) {
  switch (static_cast<RecordType>(type)) {
    case RecordType::kImu:
      return "imu";
    case RecordType::kEncoder:
      return "encoder";
    case RecordType::kCommand:
      return "command";
    case RecordType::kStateChange:
      return "state-change";
    case RecordType::kEstimate:
      return "estimate";
    case RecordType::kEstimatorStep:
      return "estimator-step";
    case RecordType::kNavSettings:
      return "nav-settings";
    case RecordType::kNavOutput:
      return "nav-output";
    case RecordType::kNavRequest:
      return "nav-request";
  }
  return "unknown";
}

bool bitwise_equal(const Record& a, const Record& b) {
  if (a.index() != b.index() || record_time_ns(a) != record_time_ns(b)) return false;
  // Encoding is exactly the bit patterns: compare those.
  std::array<std::uint8_t, kMaxRecordBytes> ea{}, eb{};
  const std::size_t na = encode_record(a, ea);
  const std::size_t nb = encode_record(b, eb);
  return na == nb && std::equal(ea.begin(), ea.begin() + static_cast<std::ptrdiff_t>(na), eb.begin());
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

void encode_file_header(const FileHeader& h, std::span<std::uint8_t, kFileHeaderBytes> out) {
  Out o(out);
  o.bytes(kFileMagic);
  o.u16(h.version);
  o.u16(static_cast<std::uint16_t>(kFileHeaderBytes));
  o.u32(h.file_index);
  o.u32(h.flags);
  o.i64(h.created_unix_ns);
  o.u32(crc32(out.first(kFileHeaderBytes - 4)));
}

std::optional<FileHeader> decode_file_header(std::span<const std::uint8_t> in, std::string& why) {
  if (in.size() < kFileHeaderBytes) {
    why = "file shorter than the " + std::to_string(kFileHeaderBytes) + "-byte header";
    return std::nullopt;
  }
  if (!std::equal(kFileMagic.begin(), kFileMagic.end(), in.begin())) {
    why = "not a rotahrs log (bad magic)";
    return std::nullopt;
  }
  In r(in.subspan(8, kFileHeaderBytes - 8));
  FileHeader h;
  h.version = r.u16();
  const std::uint16_t header_bytes = r.u16();
  h.file_index = r.u32();
  h.flags = r.u32();
  h.created_unix_ns = r.i64();
  const std::uint32_t stored = r.u32();
  if (stored != crc32(in.first(kFileHeaderBytes - 4))) {
    why = "header CRC mismatch";
    return std::nullopt;
  }
  if (h.version > kFormatVersion || header_bytes != kFileHeaderBytes) {
    why = "format version " + std::to_string(h.version) + " is newer than this reader's " +
          std::to_string(kFormatVersion);
    return std::nullopt;
  }
  return h;
}

std::size_t encoded_size(const Record& r) { return kRecordHeaderBytes + payload_size(r) + kRecordCrcBytes; }

std::size_t encode_record(const Record& r, std::span<std::uint8_t> out) {
  const std::size_t payload = payload_size(r);
  const std::size_t total = kRecordHeaderBytes + payload + kRecordCrcBytes;
  if (out.size() < total) return 0;
  Out o(out);
  o.bytes(kRecordSync);
  o.u16(static_cast<std::uint16_t>(record_type(r)));
  o.u16(static_cast<std::uint16_t>(payload));
  o.i64(record_time_ns(r));
  encode_payload(r, o);
  o.u32(crc32(out.subspan(kRecordSync.size(), kRecordHeaderBytes - kRecordSync.size() + payload)));
  return o.pos();
}

std::optional<Record> decode_payload(std::uint16_t type, std::int64_t t_ns, std::span<const std::uint8_t> payload,
                                     std::string& why) {
  In in(payload);
  std::optional<Record> out;
  switch (static_cast<RecordType>(type)) {
    case RecordType::kImu: {
      ImuSample s;
      s.t_ns = t_ns;
      for (int i = 0; i < 3; ++i) s.gyro_rad_s[i] = in.f64();
      for (int i = 0; i < 3; ++i) s.accel_m_s2[i] = in.f64();
      s.temperature_degC = in.f64();
      out = s;
      break;
    }
    case RecordType::kEncoder: {
      EncoderSample s;
      s.t_ns = t_ns;
      s.angles.outer_z_rad = in.f64();
      s.angles.inner_y_rad = in.f64();
      out = s;
      break;
    }
    case RecordType::kCommand: {
      CommandRecord c;
      c.t_ns = t_ns;
      c.code = in.u16();
      c.argument = in.text();
      out = std::move(c);
      break;
    }
    case RecordType::kStateChange: {
      StateChangeRecord s;
      s.t_ns = t_ns;
      s.from_state = in.u16();
      s.to_state = in.u16();
      s.reason = in.text();
      out = std::move(s);
      break;
    }
    case RecordType::kEstimate: {
      EstimateRecord e;
      e.t_ns = t_ns;
      const double w = in.f64(), x = in.f64(), y = in.f64(), z = in.f64();
      e.q_b_n = Quat(w, x, y, z);
      e.table.outer_z_rad = in.f64();
      e.table.inner_y_rad = in.f64();
      e.vehicle.pitch_deg = in.f64();
      e.vehicle.roll_deg = in.f64();
      e.vehicle.heading_deg = in.f64();
      out = e;
      break;
    }
    case RecordType::kEstimatorStep: {
      EstimatorStepRecord s;
      s.t_ns = t_ns;
      const std::uint8_t v = in.u8();
      if (v > 1) {
        why = "estimator-step record: rotation_active byte " + std::to_string(v) + " is not 0 or 1";
        return std::nullopt;
      }
      s.rotation_active = v == 1;
      out = s;
      break;
    }
    case RecordType::kNavSettings: {
      NavSettingsRecord s;
      s.t_ns = t_ns;
      const std::uint16_t fields = in.u16();
      if (in.ok() && fields != kNavSettingsFields) {
        why = "nav-settings record has " + std::to_string(fields) + " fields, this build has " +
              std::to_string(kNavSettingsFields) + " (a log from another version: replay it with --config)";
        return std::nullopt;
      }
      for_each_setting(s.settings, [&in](auto& v) { v = static_cast<std::remove_reference_t<decltype(v)>>(in.f64()); });
      out = s;
      break;
    }
    case RecordType::kNavOutput: {
      NavOutput n;
      n.t_ns = t_ns;
      for_each_output_double(n, [&in](double& v) { v = in.f64(); });
      const std::uint8_t state = in.u8();
      if (state > static_cast<std::uint8_t>(NavState::kNavigating)) {
        why = "nav-output record: state " + std::to_string(state) + " unknown";
        return std::nullopt;
      }
      n.state = static_cast<NavState>(state);
      const std::uint8_t bits = in.u8();
      std::uint8_t bit = 0;
      for_each_flag(n.flags, [&](bool& v) { v = ((bits >> bit++) & 1u) != 0; });
      for_each_counter(n.counters, [&in](std::uint64_t& v) { v = static_cast<std::uint64_t>(in.le(8)); });
      out = n;
      break;
    }
    case RecordType::kNavRequest: {
      NavRequestRecord q;
      q.t_ns = t_ns;
      const std::uint8_t kind = in.u8();
      if (kind > static_cast<std::uint8_t>(NavRequestRecord::Kind::kSetInstallation)) {
        why = "nav-request record: kind " + std::to_string(kind) + " unknown";
        return std::nullopt;
      }
      q.kind = static_cast<NavRequestRecord::Kind>(kind);
      q.heading_deg = in.f64();
      for (double& v : q.C_b_r) v = in.f64();
      out = q;
      break;
    }
    default:
      why = "unknown record type " + std::to_string(type);
      return std::nullopt;
  }
  if (!in.done()) {
    why = std::string(record_type_name(type)) + " record payload of " + std::to_string(payload.size()) +
          " bytes does not match its type";
    return std::nullopt;
  }
  return out;
}

}  // namespace rotahrs::record
