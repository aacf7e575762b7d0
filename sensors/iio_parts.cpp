#include "sensors/iio_parts.hpp"

#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <string>

namespace rotahrs::sensors {
namespace {

constexpr double k16 = 65536.0;  // the ADIS 32-bit channels: 16-bit sensitivity << 16

// ADIS1647x, ADIS1646x: one range per variant. Datasheet 16-bit sensitivities
// (ADIS16470 Rev. C, ADIS16475 Rev. D, ADIS16477 Rev. C, ADIS16465 Rev. C,
// ADIS16467 Rev. B); the driver's gyro_max_scale / accel_max_scale carry the
// same numbers (IIO_RAD_TO_DEGREE(40 << 16), IIO_M_S_2_TO_G(4000 << 16), ...).
constexpr std::array<double, 1> kGyro160{160.0 * k16};  // +-125 deg/s (-1)
constexpr std::array<double, 1> kGyro40{40.0 * k16};    // +-500 deg/s (-2)
constexpr std::array<double, 1> kGyro10{10.0 * k16};    // +-2000 deg/s (-3, 16470)
constexpr std::array<double, 1> kAccel8g{4000.0 * k16};
constexpr std::array<double, 1> kAccel40g{800.0 * k16};
// ADIS1650x (but ADIS16501) specify the accelerometer in m/s^2: the driver's
// chip_info gives accel_max_val / accel_max_scale = 392 (ADIS16500, -16507)
// or 78 (ADIS16505) m/s^2 over 32000 << 16 LSB. Written here per g for the
// common formula. These come from the driver, not a datasheet table: the
// ADIS16505 front page says 78.4 m/s^2, so the driver's integer 78 may be
// rounded by 0.5 % (docs/hardware.md, what needs a board).
constexpr double k32000 = 32000.0 * k16;
constexpr std::array<double, 1> kAccel392{k32000 / 392.0 * kIioStandardGravity_m_s2};
constexpr std::array<double, 1> kAccel78{k32000 / 78.0 * kIioStandardGravity_m_s2};

// ICM-426xx: 16-bit FIFO data, selectable full scale (in_*_scale_available).
// inv_icm42600_gyro.c:193-244, inv_icm42600_accel.c:297-328 list the same
// ranges as full-scale / 32768.
constexpr std::array<double, 8> kIcmGyro{32768.0 / 2000, 32768.0 / 1000, 32768.0 / 500,   32768.0 / 250,
                                         32768.0 / 125,  32768.0 / 62.5, 32768.0 / 31.25, 32768.0 / 15.625};
constexpr std::array<double, 8> kIcm42686Gyro{32768.0 / 4000, 32768.0 / 2000, 32768.0 / 1000, 32768.0 / 500,
                                              32768.0 / 250,  32768.0 / 125,  32768.0 / 62.5, 32768.0 / 31.25};
constexpr std::array<double, 4> kIcmAccel{32768.0 / 16, 32768.0 / 8, 32768.0 / 4, 32768.0 / 2};
constexpr std::array<double, 5> kIcm42686Accel{32768.0 / 32, 32768.0 / 16, 32768.0 / 8, 32768.0 / 4, 32768.0 / 2};

const std::array<IioPart, 28> kParts = {{
    {"adis16470", "drivers/iio/imu/adis16475.c:899", true, true, kGyro10, kAccel40g},
    {"adis16475-1", "drivers/iio/imu/adis16475.c:918", true, true, kGyro160, kAccel8g},
    {"adis16475-2", "drivers/iio/imu/adis16475.c:937", true, true, kGyro40, kAccel8g},
    {"adis16475-3", "drivers/iio/imu/adis16475.c:956", true, true, kGyro10, kAccel8g},
    {"adis16477-1", "drivers/iio/imu/adis16475.c:975", true, true, kGyro160, kAccel40g},
    {"adis16477-2", "drivers/iio/imu/adis16475.c:995", true, true, kGyro40, kAccel40g},
    {"adis16477-3", "drivers/iio/imu/adis16475.c:1015", true, true, kGyro10, kAccel40g},
    {"adis16465-1", "drivers/iio/imu/adis16475.c:1035", true, true, kGyro160, kAccel8g},
    {"adis16465-2", "drivers/iio/imu/adis16475.c:1054", true, true, kGyro40, kAccel8g},
    {"adis16465-3", "drivers/iio/imu/adis16475.c:1073", true, true, kGyro10, kAccel8g},
    {"adis16467-1", "drivers/iio/imu/adis16475.c:1092", true, true, kGyro160, kAccel40g},
    {"adis16467-2", "drivers/iio/imu/adis16475.c:1111", true, true, kGyro40, kAccel40g},
    {"adis16467-3", "drivers/iio/imu/adis16475.c:1130", true, true, kGyro10, kAccel40g},
    {"adis16500", "drivers/iio/imu/adis16475.c:1149", true, true, kGyro10, kAccel392},
    {"adis16501", "drivers/iio/imu/adis16475.c:1170", true, true, kGyro40, kAccel40g},
    {"adis16505-1", "drivers/iio/imu/adis16475.c:1191", true, true, kGyro160, kAccel78},
    {"adis16505-2", "drivers/iio/imu/adis16475.c:1212", true, true, kGyro40, kAccel78},
    {"adis16505-3", "drivers/iio/imu/adis16475.c:1233", true, true, kGyro10, kAccel78},
    {"adis16507-1", "drivers/iio/imu/adis16475.c:1254", true, true, kGyro160, kAccel392},
    {"adis16507-2", "drivers/iio/imu/adis16475.c:1275", true, true, kGyro40, kAccel392},
    {"adis16507-3", "drivers/iio/imu/adis16475.c:1296", true, true, kGyro10, kAccel392},
    {"icm42600", "drivers/iio/imu/inv_icm42600/inv_icm42600_core.c:147", false, true, kIcmGyro, kIcmAccel},
    {"icm42602", "drivers/iio/imu/inv_icm42600/inv_icm42600_core.c:152", false, true, kIcmGyro, kIcmAccel},
    {"icm42605", "drivers/iio/imu/inv_icm42600/inv_icm42600_core.c:157", false, true, kIcmGyro, kIcmAccel},
    {"icm42622", "drivers/iio/imu/inv_icm42600/inv_icm42600_core.c:167", false, true, kIcmGyro, kIcmAccel},
    {"icm42631", "drivers/iio/imu/inv_icm42600/inv_icm42600_core.c:177", false, true, kIcmGyro, kIcmAccel},
    {"icm42686", "drivers/iio/imu/inv_icm42600/inv_icm42600_core.c:162", false, true, kIcm42686Gyro, kIcm42686Accel},
    {"icm42688", "drivers/iio/imu/inv_icm42600/inv_icm42600_core.c:172", false, true, kIcmGyro, kIcmAccel},
}};

bool ends_with(std::string_view s, std::string_view tail) {
  return s.size() >= tail.size() && s.substr(s.size() - tail.size()) == tail;
}

}  // namespace

std::span<const IioPart> iio_parts() { return kParts; }

const IioPart* find_iio_part(std::string_view device_name) {
  std::string_view part = device_name;
  // inv_icm42600_gyro.c:753 and inv_icm42600_accel.c:847 name the two
  // devices "%s-gyro" and "%s-accel" after the chip.
  for (std::string_view tail : {std::string_view("-gyro"), std::string_view("-accel")}) {
    if (part.rfind("icm", 0) == 0 && ends_with(part, tail)) part.remove_suffix(tail.size());
  }
  for (const IioPart& p : kParts) {
    if (p.name == part) return &p;
  }
  return nullptr;
}

const char* iio_part_refusal(std::string_view device_name) {
  // adis16475.c:777-791: adis16575_channels ends without
  // IIO_CHAN_SOFT_TIMESTAMP, so the records carry no time.
  if (device_name.rfind("adis1657", 0) == 0)
    return "the kernel's adis16475 driver gives ADIS1657x parts no timestamp channel "
           "(drivers/iio/imu/adis16475.c:777, adis16575_channels); rotahrs needs one to stamp samples";
  if (device_name.rfind("adis", 0) == 0)
    return "no full-precision scale is tabled for this ADIS variant (its sysfs scale has 9 decimals, "
           "too few digits to be used as is; sensors/iio_parts.cpp lists the checked parts)";
  return nullptr;
}

double iio_full_precision_scale(std::span<const double> lsb_per_unit, double unit_si, std::string_view printed) {
  const std::string text(printed);
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end == text.c_str()) return 0.0;
  const std::size_t dot = text.find('.');
  const std::size_t decimals = dot == std::string::npos ? 0 : text.size() - dot - 1;
  const double last_digit = std::pow(10.0, -static_cast<double>(decimals));
  double best = 0.0, best_err = std::numeric_limits<double>::infinity();
  for (double lsb : lsb_per_unit) {
    const double scale = unit_si / lsb;
    // The kernel truncates (IIO_VAL_FRACTIONAL, industrialio-core.c:668) or
    // rounds in its own tables (ICM): within one last digit either way; the
    // relative term covers the driver's pi = 3.14159 (iio.h IIO_RAD_TO_DEGREE).
    const double err = std::abs(scale - value);
    if (err <= last_digit * (1.0 + 1e-9) + 1e-6 * scale && err < best_err) {
      best = scale;
      best_err = err;
    }
  }
  return best;
}

}  // namespace rotahrs::sensors
