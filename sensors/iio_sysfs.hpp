#pragma once
// Reading and writing sysfs attributes (IIO devices, counters). Setup-time
// only: these allocate and throw. Every error names the file and the errno
// text, because a wrong sysfs path or a missing udev rule is the usual cause.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rotahrs::sensors {

// A hardware backend could not be set up or has failed; what() names the
// file or device and the reason.
class HardwareError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Whole attribute with trailing whitespace removed.
std::string read_attr(const std::filesystem::path& file);
// Writes value followed by a newline, as `echo value > file` would.
void write_attr(const std::filesystem::path& file, std::string_view value);
double read_attr_double(const std::filesystem::path& file);
long long read_attr_int(const std::filesystem::path& file);

// Strict number parsing of a whole string (after trimming whitespace); throws
// HardwareError "<where>: ..." on anything else.
double parse_double(std::string_view text, const std::string& where);
long long parse_int(std::string_view text, const std::string& where);

// "a, b, c" for the lists in error messages (names found, values offered); "none" when empty.
std::string join_list(const std::vector<std::string>& items);

}  // namespace rotahrs::sensors
