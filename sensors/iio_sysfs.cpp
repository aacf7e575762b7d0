#include "sensors/iio_sysfs.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>

namespace rotahrs::sensors {
namespace {

std::string errno_text(int e) { return std::strerror(e); }

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

// Closes the descriptor on every exit path.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string read_attr(const std::filesystem::path& file) {
  Fd f{::open(file.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) throw HardwareError(file.string() + ": cannot open for reading: " + errno_text(errno));
  std::string out;
  std::array<char, 256> buf{};
  // sysfs attributes are at most a page; the bound keeps a runaway file
  // (e.g. a FIFO put there by mistake) from looping forever.
  for (int i = 0; i < 64; ++i) {
    const ssize_t n = ::read(f.fd, buf.data(), buf.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      throw HardwareError(file.string() + ": read failed: " + errno_text(errno));
    }
    if (n == 0) return std::string(trim(out));
    out.append(buf.data(), static_cast<std::size_t>(n));
  }
  throw HardwareError(file.string() + ": longer than a sysfs attribute can be");
}

void write_attr(const std::filesystem::path& file, std::string_view value) {
  Fd f{::open(file.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC)};
  if (f.fd < 0) throw HardwareError(file.string() + ": cannot open for writing: " + errno_text(errno));
  std::string line(value);
  line += '\n';
  const ssize_t n = ::write(f.fd, line.data(), line.size());
  if (n < 0) throw HardwareError(file.string() + ": writing '" + std::string(value) + "' failed: " + errno_text(errno));
  if (static_cast<std::size_t>(n) != line.size()) throw HardwareError(file.string() + ": short write");
}

double parse_double(std::string_view text, const std::string& where) {
  const std::string_view t = trim(text);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc{} || end != t.data() + t.size()) {
    throw HardwareError(where + ": expected a number, found '" + std::string(t) + "'");
  }
  return v;
}

long long parse_int(std::string_view text, const std::string& where) {
  const std::string_view t = trim(text);
  long long v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc{} || end != t.data() + t.size()) {
    throw HardwareError(where + ": expected an integer, found '" + std::string(t) + "'");
  }
  return v;
}

double read_attr_double(const std::filesystem::path& file) { return parse_double(read_attr(file), file.string()); }
long long read_attr_int(const std::filesystem::path& file) { return parse_int(read_attr(file), file.string()); }

std::string join_list(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out.append(out.empty() ? "" : ", ").append(s);
  return out.empty() ? std::string("none") : out;
}

}  // namespace rotahrs::sensors
