#include "sensors/encoder_counter.hpp"

#include <fcntl.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

#include "sensors/iio_sysfs.hpp"

namespace fs = std::filesystem;

// Kernel facts below are from Linux 6.12.122 (Debian linux-source-6.12);
// paths are under drivers/counter/ unless they say otherwise.
namespace rotahrs::sensors {
namespace {

bool present(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// u64 attributes are "%llu\n" (counter-sysfs.c:326, :440).
std::uint64_t parse_u64(const std::string& text, const fs::path& file) {
  std::uint64_t v = 0;
  const auto [end, err] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || err != std::errc{} || end != text.data() + text.size())
    throw HardwareError(file.string() + ": expected an unsigned integer, found '" + text + "'");
  return v;
}

// *_available lists one value per line (counter-sysfs.c:479-490).
std::vector<std::string> available(const fs::path& file) {
  std::vector<std::string> out;
  std::istringstream in(read_attr(file));
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace

void CounterEncoder::set_function(const fs::path& count_dir) const {
  const fs::path function = count_dir / "function";
  // A driver without function_write (intel-qep.c:146-150) gets a 0444 file
  // (counter-sysfs.c:609-616) that even root cannot open for writing
  // (fs/kernfs/file.c:623, :636-638; sysfs sets the check, fs/sysfs/mount.c:101): write only when it differs.
  if (read_attr(function) == settings_.function) return;
  // A function not in function_available (counter-sysfs.c:514-517, named
  // at :553) is a bare EINVAL from the write (:250-253).
  if (const fs::path avail = count_dir / "function_available"; present(avail)) {
    const std::vector<std::string> offered = available(avail);
    if (std::find(offered.begin(), offered.end(), settings_.function) == offered.end())
      throw HardwareError(avail.string() + ": function '" + settings_.function +
                          "' is not offered (offered: " + join_list(offered) + ")");
  }
  write_attr(function, settings_.function);
  // The driver may map it to another mode (function_read, counter-sysfs.c:204).
  if (const std::string now = read_attr(function); now != settings_.function)
    throw HardwareError(function.string() + ": reads '" + now + "' after writing '" + settings_.function + "'");
}

void CounterEncoder::check_synapses(const fs::path& count_dir) const {
  // "quadrature x4: any state transition on either quadrature pair signals
  // updates the count" (Documentation/ABI/testing/sysfs-bus-counter:235-238),
  // and signalZ_action names the edges of signal Z that do (:273-294). The
  // files are countY/signal<Z>_action, Z the signal's index on the device
  // (counter-sysfs.c:907-909), with the synapse's index in the count as
  // signal<Z>_action_component_id (:924). Every driver lists A then B first
  // (ti-eqep.c:402-413, intel-qep.c:169-173, stm32-timer-cnt.c:578-588,
  // 104-quad-8.c:1118-1133), the index or clock synapses after them.
  struct Synapse {
    std::size_t id;
    fs::path action;
  };
  std::vector<Synapse> synapses;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(count_dir, ec)) {
    const std::string name = e.path().filename().string();
    constexpr std::string_view kPrefix = "signal", kSuffix = "_action";
    if (name.size() <= kPrefix.size() + kSuffix.size() || name.rfind(kPrefix, 0) != 0 ||
        name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0)
      continue;
    const std::string z = name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
    if (!std::all_of(z.begin(), z.end(), [](unsigned char c) { return std::isdigit(c) != 0; })) continue;
    // Without component ids (before 5.16) fall back to the signal order.
    const fs::path id_file = count_dir / (name + "_component_id");
    const std::size_t id = present(id_file) ? parse_u64(read_attr(id_file), id_file) : 1000 + std::stoul(z);
    synapses.push_back({id, e.path()});
  }
  std::sort(synapses.begin(), synapses.end(), [](const Synapse& a, const Synapse& b) { return a.id < b.id; });
  if (synapses.size() < 2)
    throw HardwareError(count_dir.string() + ": quadrature x4 needs the A and B synapses (signal<Z>_action), found " +
                        std::to_string(synapses.size()));
  for (std::size_t i = 0; i < 2; ++i) {
    const fs::path& f = synapses[i].action;
    if (const std::string a = read_attr(f); a != "both edges")
      throw HardwareError(f.string() + ": reads '" + a + "'; in quadrature x4 both edges of A and B count" +
                          " (expected 'both edges')");
  }
}

void CounterEncoder::check_range(const fs::path& count_dir) const {
  // The unwrap needs a count that runs 0 ... ceiling and wraps (ABI :61-91):
  // "normal" or "modulo-n"; "range limit" freezes at the limits and
  // "non-recycle" stops counting at a wrap (104-quad-8.c:1143-1148 offers all four).
  if (const fs::path mode = count_dir / "count_mode"; present(mode)) {
    if (const std::string m = read_attr(mode); m != "normal" && m != "modulo-n")
      throw HardwareError(mode.string() + ": count mode '" + m +
                          "' does not wrap through the ceiling; set 'normal' or 'modulo-n'");
  }
  // The only driver with a floor fixes it at 0 (104-quad-8.c:699-704).
  if (const fs::path floor = count_dir / "floor"; present(floor)) {
    if (const std::uint64_t f = parse_u64(read_attr(floor), floor); f != 0)
      throw HardwareError(floor.string() + ": floor " + std::to_string(f) + ", but counts are unwrapped from 0");
  }
}

void CounterEncoder::set_ceiling(const fs::path& count_dir) {
  const fs::path ceiling = count_dir / "ceiling";
  if (!present(ceiling)) {
    if (settings_.ceiling != 0)
      throw HardwareError(ceiling.string() + ": no such attribute, cannot set the ceiling " +
                          std::to_string(settings_.ceiling));
    return;  // wraps at 2^64 as far as the ABI tells
  }
  std::uint64_t now = parse_u64(read_attr(ceiling), ceiling);
  if (settings_.ceiling != 0 && now != settings_.ceiling) {
    // intel-qep refuses a ceiling while enabled (EBUSY, intel-qep.c:197-200);
    // pausing keeps the count (ABI :179-184), and set_enable() resumes.
    if (const fs::path en = count_dir / "enable"; present(en) && read_attr(en) == "1") write_attr(en, "0");
    // None of ti-eqep.c:334-346, intel-qep.c:187-210, stm32-timer-cnt.c:184-197
    // touches the count; 104-quad-8 takes a ceiling only in range-limit and
    // modulo-n modes (EINVAL otherwise, 104-quad-8.c:881-890).
    write_attr(ceiling, std::to_string(settings_.ceiling));
    now = parse_u64(read_attr(ceiling), ceiling);
    if (now != settings_.ceiling)
      throw HardwareError(ceiling.string() + ": reads " + std::to_string(now) + " after writing " +
                          std::to_string(settings_.ceiling));
  }
  // ti-eqep's probe never sets QPOSMAX (ti-eqep.c:463-530): a counter left
  // at 0 has one value and never moves.
  if (now == 0) throw HardwareError(ceiling.string() + ": ceiling 0, the count cannot move; set the encoder's ceiling");
  ceiling_ = now;
}

void CounterEncoder::set_enable(const fs::path& count_dir) const {
  const fs::path en = count_dir / "enable";
  if (!settings_.enable || !present(en)) return;
  // A boolean: written through kstrtobool (counter-sysfs.c:146-148), shown
  // as "%u" of !!value (:129-133). Enabling resumes, it does not reset the
  // count (ABI :179-184); intel-qep starts disabled (intel-qep.c:91-94).
  if (read_attr(en) != "1") write_attr(en, "1");
  if (const std::string now = read_attr(en); now != "1")
    throw HardwareError(en.string() + ": reads '" + now + "' after writing 1");
}

CounterEncoder::CounterEncoder(CounterEncoderSettings settings) : settings_(std::move(settings)) {
  const fs::path dev = !settings_.counter.empty() && settings_.counter.front() == '/'
                           ? fs::path(settings_.counter)
                           : settings_.sysfs_root / "bus/counter/devices" / settings_.counter;
  const fs::path count_dir = dev / ("count" + std::to_string(settings_.count_index));
  std::error_code ec;
  if (!fs::is_directory(count_dir, ec)) {
    throw HardwareError(count_dir.string() + ": no such counter count (is the counter driver loaded?)");
  }
  if (!settings_.function.empty()) set_function(count_dir);
  if (const fs::path f = count_dir / "function"; present(f) && read_attr(f) == "quadrature x4")
    check_synapses(count_dir);
  check_range(count_dir);
  set_ceiling(count_dir);
  set_enable(count_dir);
  count_file_ = count_dir / "count";
  fd_ = ::open(count_file_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw HardwareError(count_file_.string() + ": cannot open: " + std::strerror(errno));
  if (const CounterRead r = read(); !r.ok) throw HardwareError(describe(r));
}

CounterEncoder::~CounterEncoder() {
  if (fd_ >= 0) ::close(fd_);
}

CounterRead CounterEncoder::read() {
  CounterRead r;
  std::array<char, 32> buf{};  // "%llu\n" (counter-sysfs.c:326): at most 21 bytes
  // sysfs regenerates the attribute on every read from offset 0. After an
  // unbind the open file reads ENODEV (fs/kernfs/file.c:179-180 through
  // seq_read_iter, :302-303).
  const ssize_t n = settings_.syscalls.pread(fd_, buf.data(), buf.size(), 0);
  if (n < 0) {
    r.error_number = errno;
    return r;
  }
  std::size_t len = static_cast<std::size_t>(n);
  while (len > 0 && (buf[len - 1] == '\n' || buf[len - 1] == ' ')) --len;
  std::uint64_t raw = 0;
  const auto [end, err] = std::from_chars(buf.data(), buf.data() + len, raw);
  if (len == 0 || err != std::errc{} || end != buf.data() + len || raw > ceiling_) return r;
  // The count takes every value 0 ... ceiling (count_write refuses only
  // values above it: ti-eqep.c:147-149, stm32-timer-cnt.c:77-79) and an
  // overflow is "increased past ceiling" (include/uapi/linux/counter.h:54-57),
  // so it wraps modulo ceiling + 1. Take the shorter way round, right as
  // long as we read more often than half a wrap.
  if (!have_previous_) {
    // The first value counts from the hardware's zero; above half the range
    // it is a negative count that wrapped.
    have_previous_ = true;
    previous_raw_ = raw;
    count_ = ceiling_ == UINT64_MAX ? static_cast<std::int64_t>(raw)
             : raw > ceiling_ / 2   ? -static_cast<std::int64_t>(ceiling_ - raw) - 1
                                    : static_cast<std::int64_t>(raw);
  }
  std::int64_t delta = 0;
  if (ceiling_ == UINT64_MAX) {
    delta = static_cast<std::int64_t>(raw - previous_raw_);
  } else {
    const std::uint64_t m = ceiling_ + 1;
    const std::uint64_t d = (raw + (m - previous_raw_)) % m;
    delta = d > m / 2 ? -static_cast<std::int64_t>(m - d) : static_cast<std::int64_t>(d);
  }
  previous_raw_ = raw;
  count_ += delta;
  r.ok = true;
  r.count = count_;
  return r;
}

std::string CounterEncoder::describe(const CounterRead& r) const {
  if (r.ok) return count_file_.string() + ": count " + std::to_string(r.count);
  if (r.error_number == ENODEV)
    return count_file_.string() + ": counter vanished (driver unbound or device removed): " + std::strerror(ENODEV);
  if (r.error_number != 0) return count_file_.string() + ": read failed: " + std::strerror(r.error_number);
  return count_file_.string() + ": contents are not a count within the ceiling " + std::to_string(ceiling_);
}

}  // namespace rotahrs::sensors
