#include "record/log_format.hpp"

#include <algorithm>
#include <bit>
#include <boost/crc.hpp>
#include <cstring>
#include <iterator>
#include <string_view>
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

template <typename T>
concept HasFields = requires(T& t) {
  for_each_field(t, [](const char*, auto&) {});
};
template <typename T>
struct IsStdArray : std::false_type {};
template <typename T, std::size_t N>
struct IsStdArray<std::array<T, N>> : std::true_type {};

// The payload fields of a record: all of its field list but t_ns, which the
// record header carries.
template <typename R, typename Fn>
void payload_fields(R& r, Fn&& fn) {
  for_each_field(r, [&](const char* name, auto& v) {
    if (std::string_view(name) != "t_ns") fn(name, v);
  });
}

// Bytes of one field, leaves in field-list order, little-endian: bools and
// enums one byte each (enums as their value), integers by their width,
// doubles by their bit pattern, Vec3/Mat3 (row-major)/Quat (w x y z) as
// doubles, strings as u16 length + bytes.
template <typename T>
std::size_t field_bytes(const T& v) {
  if constexpr (std::is_same_v<T, bool> || std::is_enum_v<T>) {
    static_assert(sizeof(T) == 1, "enums in records are one byte");
    return 1;
  } else if constexpr (std::is_arithmetic_v<T>) {
    return sizeof(T);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return 2 + std::min(v.size(), kMaxTextBytes);
  } else if constexpr (std::is_same_v<T, Vec3>) {
    return 3 * 8;
  } else if constexpr (std::is_same_v<T, Mat3>) {
    return 9 * 8;
  } else if constexpr (std::is_same_v<T, Quat>) {
    return 4 * 8;
  } else if constexpr (IsStdArray<T>::value) {
    std::size_t n = 0;
    for (const auto& x : v) n += field_bytes(x);
    return n;
  } else if constexpr (HasFields<const T>) {
    std::size_t n = 0;
    for_each_field(v, [&n](const char*, const auto& x) { n += field_bytes(x); });
    return n;
  } else {
    static_assert(sizeof(T) == 0, "no encoding for this field type");  // false, but only when instantiated
  }
}

template <typename T>
void put(Out& o, const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    o.u8(v ? 1 : 0);
  } else if constexpr (std::is_enum_v<T>) {
    o.u8(static_cast<std::uint8_t>(v));
  } else if constexpr (std::is_same_v<T, double>) {
    o.f64(v);
  } else if constexpr (std::is_integral_v<T>) {
    const auto u = static_cast<std::uint64_t>(v);
    for (std::size_t i = 0; i < sizeof(T); ++i) o.u8(static_cast<std::uint8_t>(u >> (8 * i)));
  } else if constexpr (std::is_same_v<T, std::string>) {
    o.text(v);
  } else if constexpr (std::is_same_v<T, Vec3>) {
    for (int i = 0; i < 3; ++i) o.f64(v[i]);
  } else if constexpr (std::is_same_v<T, Mat3>) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) o.f64(v(i, j));
  } else if constexpr (std::is_same_v<T, Quat>) {
    o.f64(v.w()), o.f64(v.x()), o.f64(v.y()), o.f64(v.z());
  } else if constexpr (IsStdArray<T>::value) {
    for (const auto& x : v) put(o, x);
  } else {
    for_each_field(v, [&o](const char*, const auto& x) { put(o, x); });
  }
}

// Reads one field; false + why (naming the field) when a byte is no valid
// value of its type. Reads past the end are caught by In::ok.
template <typename T>
bool get(In& in, T& v, const char* name, std::string& why) {
  if constexpr (std::is_same_v<T, bool> || std::is_enum_v<T>) {
    const std::uint8_t b = in.u8();
    std::uint8_t count = 2;
    if constexpr (std::is_enum_v<T>) count = enum_count(T{});
    if (in.ok() && b >= count) {
      why = std::string("field '") + name + "': value " + std::to_string(b) + " is not one of its " +
            std::to_string(count);
      return false;
    }
    if constexpr (std::is_same_v<T, bool>)
      v = b == 1;
    else
      v = static_cast<T>(b);
  } else if constexpr (std::is_same_v<T, double>) {
    v = in.f64();
  } else if constexpr (std::is_integral_v<T>) {
    v = static_cast<T>(in.le(static_cast<int>(sizeof(T))));
  } else if constexpr (std::is_same_v<T, std::string>) {
    v = in.text();
  } else if constexpr (std::is_same_v<T, Vec3>) {
    for (int i = 0; i < 3; ++i) v[i] = in.f64();
  } else if constexpr (std::is_same_v<T, Mat3>) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) v(i, j) = in.f64();
  } else if constexpr (std::is_same_v<T, Quat>) {
    const double w = in.f64(), x = in.f64(), y = in.f64(), z = in.f64();
    v = Quat(w, x, y, z);
  } else if constexpr (IsStdArray<T>::value) {
    for (auto& x : v)
      if (!get(in, x, name, why)) return false;
  } else {
    bool ok = true;
    for_each_field(v, [&](const char* n, auto& x) { ok = ok && get(in, x, n, why); });
    return ok;
  }
  return true;
}

// Leaf values of a type (the nav-settings record's build check).
template <typename T>
std::size_t leaf_count(const T& v) {
  if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T> || std::is_same_v<T, std::string>) {
    return 1;
  } else if constexpr (std::is_same_v<T, Vec3> || std::is_same_v<T, Mat3> || std::is_same_v<T, Quat>) {
    return field_bytes(v) / 8;
  } else if constexpr (IsStdArray<T>::value) {
    std::size_t n = 0;
    for (const auto& x : v) n += leaf_count(x);
    return n;
  } else {
    std::size_t n = 0;
    for_each_field(v, [&n](const char*, const auto& x) { n += leaf_count(x); });
    return n;
  }
}

template <typename R>
constexpr bool kIsNavSettings = std::is_same_v<std::decay_t<R>, NavSettingsRecord>;

std::size_t payload_size(const Record& r) {
  return std::visit(
      [](const auto& rec) {
        std::size_t n = kIsNavSettings<decltype(rec)> ? 2 : 0;
        payload_fields(rec, [&n](const char*, const auto& v) { n += field_bytes(v); });
        return n;
      },
      r);
}

void encode_payload(const Record& r, Out& o) {
  std::visit(
      [&o](const auto& rec) {
        if constexpr (kIsNavSettings<decltype(rec)>) o.u16(nav_settings_values());
        payload_fields(rec, [&o](const char*, const auto& v) { put(o, v); });
      },
      r);
}

template <typename R>
std::optional<Record> decode_fields(std::int64_t t_ns, In& in, std::string& why) {
  R rec{};
  rec.t_ns = t_ns;
  bool ok = true;
  payload_fields(rec, [&](const char* name, auto& v) { ok = ok && get(in, v, name, why); });
  if (!ok) return std::nullopt;
  return Record(std::move(rec));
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
  if (h.version != kFormatVersion || header_bytes != kFileHeaderBytes) {
    why = "format version " + std::to_string(h.version) + " (" + std::to_string(header_bytes) +
          "-byte header); this reader reads version " + std::to_string(kFormatVersion) +
          (h.version < kFormatVersion ? " (the log comes from an older rotahrsd)" : "");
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

std::uint16_t nav_settings_values() {
  static const auto n = static_cast<std::uint16_t>(leaf_count(NavigatorSettings{}));
  return n;
}

std::optional<Record> decode_payload(std::uint16_t type, std::int64_t t_ns, std::span<const std::uint8_t> payload,
                                     std::string& why) {
  In in(payload);
  std::optional<Record> out;
  switch (static_cast<RecordType>(type)) {
    case RecordType::kImu:
      out = decode_fields<ImuSample>(t_ns, in, why);
      break;
    case RecordType::kEncoder:
      out = decode_fields<EncoderSample>(t_ns, in, why);
      break;
    case RecordType::kCommand:
      out = decode_fields<CommandRecord>(t_ns, in, why);
      break;
    case RecordType::kStateChange:
      out = decode_fields<StateChangeRecord>(t_ns, in, why);
      break;
    case RecordType::kEstimate:
      out = decode_fields<EstimateRecord>(t_ns, in, why);
      break;
    case RecordType::kEstimatorStep:
      out = decode_fields<EstimatorStepRecord>(t_ns, in, why);
      break;
    case RecordType::kNavSettings: {
      const std::uint16_t values = in.u16();
      if (in.ok() && values != nav_settings_values()) {
        why = "nav-settings record has " + std::to_string(values) + " values, this build has " +
              std::to_string(nav_settings_values()) + " (a log from another version: replay it with --config)";
        return std::nullopt;
      }
      out = decode_fields<NavSettingsRecord>(t_ns, in, why);
      break;
    }
    case RecordType::kNavOutput:
      out = decode_fields<NavOutput>(t_ns, in, why);
      break;
    case RecordType::kNavRequest:
      out = decode_fields<NavRequestRecord>(t_ns, in, why);
      break;
    default:
      why = "unknown record type " + std::to_string(type);
      return std::nullopt;
  }
  if (!out) {
    why = std::string(record_type_name(type)) + " record: " + why;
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
