#pragma once
// The IIO buffer record format: scan-element types, the record layout the
// kernel packs (enabled channels in index order, each aligned to its storage
// size, the record padded to the largest element) and decoding to SI units.
// Parsing and layout happen at setup; decode_record() is real-time safe (no
// allocation, no logging, no exceptions).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/samples.hpp"

namespace rotahrs::sensors {

// One `<channel>_type` file: "[be|le]:[s|u]bits/storagebits[Xrepeat]>>shift".
struct IioScanType {
  bool big_endian = false;
  bool is_signed = false;
  unsigned bits = 0;           // significant bits
  unsigned storage_bytes = 0;  // 1, 2, 4 or 8
  unsigned shift = 0;          // right shift before masking to bits
};

// Throws HardwareError "<where>: ..." on anything but a well-formed type with
// repeat 1 (repeated channels are not used by IMU drivers).
IioScanType parse_iio_scan_type(std::string_view text, const std::string& where);

// What a channel measures, from its sysfs name.
enum class IioQuantity { kGyroX, kGyroY, kGyroZ, kAccelX, kAccelY, kAccelZ, kTemperature, kTimestamp, kOther };
constexpr std::size_t kIioQuantityCount = 8;  // all but kOther
// in_anglvel_x -> kGyroX, in_temp / in_temp0 -> kTemperature, ...
IioQuantity iio_quantity_from_name(std::string_view channel_name);

struct IioChannel {
  std::string name;  // e.g. "in_anglvel_x" (scan element file prefix)
  IioQuantity quantity = IioQuantity::kOther;
  int index = 0;  // scan index: order in the record
  IioScanType type;
  // SI value = (raw + offset) * scale * unit; unit converts IIO's units
  // (rad/s, m/s^2, milli-degC, ns) to ours (rad/s, m/s^2, degC, ns).
  double scale = 1.0;
  double offset = 0.0;
  double unit = 1.0;
  std::size_t byte_offset = 0;  // in the record, set by compute_iio_layout
};

struct IioRecordLayout {
  std::vector<IioChannel> channels;  // enabled channels in record order
  std::size_t record_bytes = 0;
  // channels[] position of each quantity, or -1 when the layout lacks it.
  std::array<int, kIioQuantityCount> slot{};

  bool has(IioQuantity q) const { return slot[static_cast<std::size_t>(q)] >= 0; }
  // "in_anglvel_x@0:be:s32/32>>0, ..." for error messages and logs.
  std::string describe() const;
};

// Orders by index and assigns offsets the way the kernel packs records.
// Throws HardwareError "<where>: ..." on duplicate indices.
IioRecordLayout compute_iio_layout(std::vector<IioChannel> enabled, const std::string& where);

// The raw channel value: endianness, shift, bits mask and sign extension.
std::int64_t decode_iio_raw(const IioScanType& type, const std::uint8_t* bytes);

// Fills the fields of out the layout has (t_ns, gyro, accel, temperature);
// leaves the others untouched. record must hold layout.record_bytes bytes.
void decode_iio_record(const IioRecordLayout& layout, const std::uint8_t* record, ImuSample& out);

}  // namespace rotahrs::sensors
