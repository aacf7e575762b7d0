#include "sensors/iio_layout.hpp"

#include <algorithm>
#include <charconv>

#include "sensors/iio_sysfs.hpp"

namespace rotahrs::sensors {
namespace {

// Reads an unsigned decimal at s[pos...]; advances pos. False when none.
bool take_uint(std::string_view s, std::size_t& pos, unsigned& v) {
  const auto [end, ec] = std::from_chars(s.data() + pos, s.data() + s.size(), v);
  if (ec != std::errc{} || end == s.data() + pos) return false;
  pos = static_cast<std::size_t>(end - s.data());
  return true;
}

bool take(std::string_view s, std::size_t& pos, std::string_view lit) {
  if (s.substr(pos, lit.size()) != lit) return false;
  pos += lit.size();
  return true;
}

}  // namespace

IioScanType parse_iio_scan_type(std::string_view text, const std::string& where) {
  const auto bad = [&](const std::string& why) {
    return HardwareError(where + ": bad scan type '" + std::string(text) + "' (" + why +
                         "); expected [be|le]:[s|u]bits/storagebits>>shift");
  };
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.remove_suffix(1);
  IioScanType t;
  std::size_t pos = 0;
  if (take(text, pos, "be:")) {
    t.big_endian = true;
  } else if (!take(text, pos, "le:")) {
    throw bad("endianness");
  }
  if (take(text, pos, "s")) {
    t.is_signed = true;
  } else if (!take(text, pos, "u")) {
    throw bad("sign");
  }
  unsigned storage_bits = 0;
  if (!take_uint(text, pos, t.bits)) throw bad("bits");
  if (!take(text, pos, "/") || !take_uint(text, pos, storage_bits)) throw bad("storage bits");
  if (take(text, pos, "X")) {
    unsigned repeat = 0;
    if (!take_uint(text, pos, repeat)) throw bad("repeat");
    if (repeat != 1) throw bad("repeated channels are not supported");
  }
  if (!take(text, pos, ">>") || !take_uint(text, pos, t.shift)) throw bad("shift");
  if (pos != text.size()) throw bad("trailing characters");
  if (storage_bits != 8 && storage_bits != 16 && storage_bits != 32 && storage_bits != 64) {
    throw bad("storage bits must be 8, 16, 32 or 64");
  }
  if (t.bits == 0 || t.bits + t.shift > storage_bits) throw bad("bits + shift exceed the storage bits");
  t.storage_bytes = storage_bits / 8;
  return t;
}

IioQuantity iio_quantity_from_name(std::string_view n) {
  if (n == "in_anglvel_x") return IioQuantity::kGyroX;
  if (n == "in_anglvel_y") return IioQuantity::kGyroY;
  if (n == "in_anglvel_z") return IioQuantity::kGyroZ;
  if (n == "in_accel_x") return IioQuantity::kAccelX;
  if (n == "in_accel_y") return IioQuantity::kAccelY;
  if (n == "in_accel_z") return IioQuantity::kAccelZ;
  if (n == "in_timestamp") return IioQuantity::kTimestamp;
  // Drivers name a single temperature channel in_temp or in_temp0.
  if (n == "in_temp" || n == "in_temp0") return IioQuantity::kTemperature;
  return IioQuantity::kOther;
}

std::string IioRecordLayout::describe() const {
  std::string s;
  for (const auto& c : channels) {
    if (!s.empty()) s += ", ";
    s += c.name + "@" + std::to_string(c.byte_offset) + ":" + (c.type.big_endian ? "be:" : "le:") +
         (c.type.is_signed ? "s" : "u") + std::to_string(c.type.bits) + "/" + std::to_string(c.type.storage_bytes * 8) +
         ">>" + std::to_string(c.type.shift);
  }
  return s + " (" + std::to_string(record_bytes) + " bytes)";
}

IioRecordLayout compute_iio_layout(std::vector<IioChannel> enabled, const std::string& where) {
  std::sort(enabled.begin(), enabled.end(), [](const IioChannel& a, const IioChannel& b) { return a.index < b.index; });
  IioRecordLayout layout;
  layout.slot.fill(-1);
  std::size_t bytes = 0;
  std::size_t largest = 1;
  for (std::size_t i = 0; i < enabled.size(); ++i) {
    IioChannel& c = enabled[i];
    if (i > 0 && enabled[i - 1].index == c.index) {
      throw HardwareError(where + ": channels " + enabled[i - 1].name + " and " + c.name + " share scan index " +
                          std::to_string(c.index));
    }
    const std::size_t size = c.type.storage_bytes;
    bytes = (bytes + size - 1) / size * size;
    c.byte_offset = bytes;
    bytes += size;
    largest = std::max(largest, size);
    if (c.quantity != IioQuantity::kOther) {
      int& slot = layout.slot[static_cast<std::size_t>(c.quantity)];
      if (slot >= 0) throw HardwareError(where + ": two enabled channels measure the same quantity: " + c.name);
      slot = static_cast<int>(i);
    }
  }
  layout.record_bytes = (bytes + largest - 1) / largest * largest;
  layout.channels = std::move(enabled);
  return layout;
}

std::int64_t decode_iio_raw(const IioScanType& type, const std::uint8_t* bytes) {
  std::uint64_t v = 0;
  const unsigned n = type.storage_bytes;
  for (unsigned i = 0; i < n; ++i) {
    const unsigned byte_index = type.big_endian ? i : n - 1 - i;
    v = (v << 8) | bytes[byte_index];
  }
  v >>= type.shift;
  if (type.bits < 64) {
    const std::uint64_t mask = (std::uint64_t{1} << type.bits) - 1;
    v &= mask;
    if (type.is_signed && (v >> (type.bits - 1)) != 0) v |= ~mask;  // sign-extend
  }
  return static_cast<std::int64_t>(v);
}

void decode_iio_record(const IioRecordLayout& layout, const std::uint8_t* record, ImuSample& out) {
  const auto value = [&](IioQuantity q, double& dst) {
    const int s = layout.slot[static_cast<std::size_t>(q)];
    if (s < 0) return;
    const IioChannel& c = layout.channels[static_cast<std::size_t>(s)];
    const std::int64_t raw = decode_iio_raw(c.type, record + c.byte_offset);
    dst = (static_cast<double>(raw) + c.offset) * c.scale * c.unit;
  };
  if (const int s = layout.slot[static_cast<std::size_t>(IioQuantity::kTimestamp)]; s >= 0) {
    const IioChannel& c = layout.channels[static_cast<std::size_t>(s)];
    // Kept integral: a double would round nanoseconds after 104 days of uptime.
    out.t_ns = decode_iio_raw(c.type, record + c.byte_offset);
  }
  value(IioQuantity::kGyroX, out.gyro_rad_s.x());
  value(IioQuantity::kGyroY, out.gyro_rad_s.y());
  value(IioQuantity::kGyroZ, out.gyro_rad_s.z());
  value(IioQuantity::kAccelX, out.accel_m_s2.x());
  value(IioQuantity::kAccelY, out.accel_m_s2.y());
  value(IioQuantity::kAccelZ, out.accel_m_s2.z());
  value(IioQuantity::kTemperature, out.temperature_degC);
}

}  // namespace rotahrs::sensors
