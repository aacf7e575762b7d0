#pragma once
// The installation calibration file: versioned, human-readable TOML, written
// atomically, loaded at start-up. It belongs to one IMU on one table; the
// loader refuses a file of another format version, a corrupt or truncated
// file, or a DCM that is not a rotation, each with its own error.
#include <filesystem>
#include <stdexcept>
#include <string>

#include "estimator/calibration.hpp"

namespace rotahrs::storage {

inline constexpr const char* kCalibrationFormat = "rotahrs-installation-calibration";
inline constexpr int kCalibrationVersion = 1;

struct CalibrationRecord {
  InstallCalibrationResult result;
  std::string created_utc;  // ISO 8601, e.g. 2026-12-14T09:30:00Z
  std::string imu_id;       // which IMU (serial or name)
  std::string table_id;     // which table
};

class CalibrationFileError : public std::runtime_error {
 public:
  enum class Kind { kUnreadable, kCorrupt, kWrongFormat, kWrongVersion, kInvalid };
  CalibrationFileError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

std::string format_calibration(const CalibrationRecord& rec);
CalibrationRecord parse_calibration(const std::string& text, const std::string& source);

void save_calibration(const std::filesystem::path& path, const CalibrationRecord& rec);
CalibrationRecord load_calibration(const std::filesystem::path& path);

// Current UTC time as ISO 8601.
std::string utc_now_iso8601();

}  // namespace rotahrs::storage
