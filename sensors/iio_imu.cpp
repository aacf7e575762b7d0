#include "sensors/iio_imu.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <sstream>

#include "sensors/iio_parts.hpp"
#include "sensors/iio_sysfs.hpp"

namespace fs = std::filesystem;

namespace rotahrs::sensors {
namespace {

bool is_wanted(IioQuantity q, bool want_gyro, bool want_accel) {
  switch (q) {
    case IioQuantity::kGyroX:
    case IioQuantity::kGyroY:
    case IioQuantity::kGyroZ:
      return want_gyro;
    case IioQuantity::kAccelX:
    case IioQuantity::kAccelY:
    case IioQuantity::kAccelZ:
      return want_accel;
    case IioQuantity::kTemperature:
    case IioQuantity::kTimestamp:
      return true;
    case IioQuantity::kOther:
      return false;
  }
  return false;
}

// "in_anglvel_x" -> "in_anglvel", "in_temp0" -> "in_temp": the prefix of the
// attributes a driver shares across one channel type.
std::string shared_prefix(const std::string& channel) {
  std::string p = channel;
  if (p.size() > 2 && p[p.size() - 2] == '_' && (p.back() == 'x' || p.back() == 'y' || p.back() == 'z')) {
    p.resize(p.size() - 2);
  }
  while (!p.empty() && std::isdigit(static_cast<unsigned char>(p.back()))) p.pop_back();
  return p;
}

// <channel>_<attr>, else the shared <type>_<attr>; nullopt-like empty path
// when neither exists.
fs::path channel_attr(const fs::path& dir, const std::string& channel, const std::string& attr) {
  for (const fs::path& p : {dir / (channel + "_" + attr), dir / (shared_prefix(channel) + "_" + attr)}) {
    std::error_code ec;
    if (fs::exists(p, ec)) return p;
  }
  return {};
}

std::string format_double(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

// Names of the IIO triggers the kernel has registered (trigger<M>/name,
// industrialio-trigger.c:77 names the folders, :55 prints the name).
std::vector<std::string> trigger_names(const fs::path& devices) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(devices, ec)) {
    if (e.path().filename().string().rfind("trigger", 0) != 0) continue;
    try {
      names.push_back(read_attr(e.path() / "name"));
    } catch (const HardwareError&) {
      // a trigger without a readable name cannot be the one asked for
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The number N of iio:deviceN, which is iio_device_id() (industrialio-core.c:1690).
std::string device_number(const fs::path& dir) {
  const std::string f = dir.filename().string();
  const std::string prefix = "iio:device";
  if (f.rfind(prefix, 0) != 0 || f.size() == prefix.size())
    throw HardwareError(dir.string() + ": not an iio:deviceN directory, cannot name its data-ready trigger");
  return f.substr(prefix.size());
}

// One unit of the last printed digit; 0 for an integer (IIO_VAL_INT is exact).
double last_digit(const std::string& printed) {
  const std::size_t dot = printed.find('.');
  return dot == std::string::npos ? 0.0 : std::pow(10.0, -static_cast<double>(printed.size() - dot - 1));
}

}  // namespace

fs::path find_iio_device(const fs::path& sysfs_root, const std::string& name_or_dir) {
  if (!name_or_dir.empty() && name_or_dir.front() == '/') {
    std::error_code ec;
    if (!fs::is_directory(name_or_dir, ec)) throw HardwareError(name_or_dir + ": no such IIO device directory");
    return name_or_dir;
  }
  const fs::path devices = sysfs_root / "bus/iio/devices";
  std::error_code ec;
  fs::directory_iterator it(devices, ec);
  if (ec)
    throw HardwareError(devices.string() + ": cannot list IIO devices (" + ec.message() + "; is the driver loaded?)");
  std::vector<fs::path> candidates;
  for (const auto& e : it) {
    if (e.path().filename().string().rfind("iio:device", 0) == 0) candidates.push_back(e.path());
  }
  std::sort(candidates.begin(), candidates.end());
  const bool prefix = !name_or_dir.empty() && name_or_dir.back() == '*';
  const std::string want = prefix ? name_or_dir.substr(0, name_or_dir.size() - 1) : name_or_dir;
  std::vector<std::string> seen, matched;
  std::vector<fs::path> hits;
  for (const fs::path& dir : candidates) {
    std::string name;
    try {
      name = read_attr(dir / "name");
    } catch (const HardwareError&) {
      continue;  // a device without a readable name is not the one asked for
    }
    seen.push_back(name);
    if (prefix ? name.rfind(want, 0) == 0 : name == want) {
      hits.push_back(dir);
      matched.push_back(name + " (" + dir.filename().string() + ")");
    }
  }
  if (hits.size() == 1) return hits.front();
  if (hits.size() > 1)
    throw HardwareError(devices.string() + ": '" + name_or_dir + "' matches more than one IIO device (" +
                        join_list(matched) + "): name the one to use");
  std::string hint;
  for (const std::string& n : seen) {
    // The kernel names each variant ("adis16475-2"), never the bare family.
    if (!prefix && n.rfind(want + "-", 0) == 0)
      hint = std::string("; the kernel names the variant: use '").append(n).append("' or '").append(want).append("*'");
  }
  throw HardwareError(devices.string() + ": no IIO device " + (prefix ? "matching '" : "named '") + name_or_dir +
                      "' (found: " + join_list(seen) + ")" + hint);
}

IioImu::IioImu(IioImuSettings settings) : settings_(std::move(settings)) {
  const bool split = !settings_.accel_device.empty();
  streams_.resize(split ? 2 : 1);
  try {
    setup_stream(streams_[0], settings_.device, true, !split);
    if (split) setup_stream(streams_[1], settings_.accel_device, false, true);
  } catch (...) {
    shutdown();  // disable whatever was already enabled
    throw;
  }
  double fs_hz = streams_[0].info.sampling_frequency_hz;
  if (split) fs_hz = std::min(fs_hz, streams_[1].info.sampling_frequency_hz);
  // Both halves of a split driver are stamped from one FIFO read; half a
  // period keeps neighbouring samples apart.
  pair_tolerance_ns_ = fs_hz > 0.0 ? static_cast<std::int64_t>(0.5e9 / fs_hz) : 1'000'000;
}

IioImu::~IioImu() { shutdown(); }

void IioImu::shutdown() {
  for (Stream& s : streams_) {
    if (s.fd >= 0) {
      ::close(s.fd);
      s.fd = -1;
    }
    if (!s.info.sysfs_dir.empty()) {
      try {
        write_attr(s.info.sysfs_dir / "buffer/enable", "0");
      } catch (const HardwareError&) {
        // Best effort: the device may be gone, which is why we are closing.
      }
      s.info.sysfs_dir.clear();
    }
  }
}

void IioImu::setup_stream(Stream& s, const std::string& name_or_dir, bool want_gyro, bool want_accel) {
  const fs::path dir = find_iio_device(settings_.sysfs_root, name_or_dir);
  s.info.name = read_attr(dir / "name");
  const IioPart* part = find_iio_part(s.info.name);
  if (part == nullptr) {
    if (const char* why = iio_part_refusal(s.info.name))
      throw HardwareError(std::string(dir.string()).append(": '").append(s.info.name).append("': ").append(why));
  } else {
    s.info.part = std::string(part->name);
  }
  // Changing scan elements, rate, trigger or buffer size fails with EBUSY
  // while the buffer runs, e.g. after a crash of the previous daemon.
  write_attr(dir / "buffer/enable", "0");
  s.info.sysfs_dir = dir;
  s.info.node = settings_.dev_root / dir.filename();
  select_trigger(s, part);

  const fs::path scan = dir / "scan_elements";
  std::error_code ec;
  fs::directory_iterator it(scan, ec);
  if (ec) throw HardwareError(scan.string() + ": cannot list scan elements (" + ec.message() + ")");
  std::vector<std::string> names;
  for (const auto& e : it) {
    const std::string f = e.path().filename().string();
    if (f.size() > 3 && f.compare(f.size() - 3, 3, "_en") == 0) names.push_back(f.substr(0, f.size() - 3));
  }
  std::sort(names.begin(), names.end());

  std::vector<IioChannel> enabled;
  std::string offered;
  for (const std::string& name : names) {
    offered += (offered.empty() ? "" : " ") + name;
    const IioQuantity q = iio_quantity_from_name(name);
    const bool want = is_wanted(q, want_gyro, want_accel);
    const fs::path en = scan / (name + "_en");
    write_attr(en, want ? "1" : "0");
    const long long on = read_attr_int(en);
    if (want && on != 1)
      throw HardwareError(en.string() + ": channel did not enable (reads " + std::to_string(on) + ")");
    if (on == 0) continue;
    IioChannel c;
    c.name = name;
    c.quantity = q;
    const fs::path index_file = scan / (name + "_index");
    c.index = static_cast<int>(read_attr_int(index_file));
    if (c.index < 0) throw HardwareError(index_file.string() + ": negative scan index");
    const fs::path type_file = scan / (name + "_type");
    c.type = parse_iio_scan_type(read_attr(type_file), type_file.string());
    if (q != IioQuantity::kTimestamp && q != IioQuantity::kOther) {
      const fs::path scale_file = channel_attr(dir, name, "scale");
      if (scale_file.empty())
        throw HardwareError((dir / (name + "_scale")).string() + ": no scale for channel " + name);
      const std::string printed = read_attr(scale_file);
      c.scale = parse_double(printed, scale_file.string());
      if (!std::isfinite(c.scale) || c.scale <= 0.0) throw HardwareError(scale_file.string() + ": unusable scale");
      if (q != IioQuantity::kTemperature) c.scale = full_scale(s, part, q, scale_file, printed);
      if (const fs::path off = channel_attr(dir, name, "offset"); !off.empty()) c.offset = read_attr_double(off);
      if (q == IioQuantity::kTemperature) c.unit = 1e-3;  // IIO reports milli-degC
    }
    enabled.push_back(std::move(c));
  }

  s.info.layout = compute_iio_layout(std::move(enabled), scan.string());
  const IioRecordLayout& L = s.info.layout;
  struct Required {
    IioQuantity q;
    const char* name;
    bool needed;
  };
  const Required required[] = {
      {IioQuantity::kTimestamp, "in_timestamp", true},  {IioQuantity::kGyroX, "in_anglvel_x", want_gyro},
      {IioQuantity::kGyroY, "in_anglvel_y", want_gyro}, {IioQuantity::kGyroZ, "in_anglvel_z", want_gyro},
      {IioQuantity::kAccelX, "in_accel_x", want_accel}, {IioQuantity::kAccelY, "in_accel_y", want_accel},
      {IioQuantity::kAccelZ, "in_accel_z", want_accel}};
  for (const Required& r : required) {
    if (r.needed && !L.has(r.q)) {
      throw HardwareError(scan.string() + ": layout does not match: no " + r.name +
                          " channel (device offers: " + (offered.empty() ? "nothing" : offered) + ")");
    }
  }
  if (settings_.expected_record_bytes != 0 && L.record_bytes != settings_.expected_record_bytes) {
    throw HardwareError(scan.string() + ": layout does not match: record is " + std::to_string(L.record_bytes) +
                        " bytes, expected " + std::to_string(settings_.expected_record_bytes) + ": " + L.describe());
  }

  if (!settings_.timestamp_clock.empty()) {
    const fs::path clock = dir / "current_timestamp_clock";
    write_attr(clock, settings_.timestamp_clock);
    if (const std::string now = read_attr(clock); now != settings_.timestamp_clock) {
      throw HardwareError(clock.string() + ": reads '" + now + "' after writing '" + settings_.timestamp_clock + "'");
    }
  }
  set_sampling_frequency(s);
  write_attr(dir / "buffer/length", std::to_string(settings_.buffer_length));
  if (settings_.watermark != 0) write_attr(dir / "buffer/watermark", std::to_string(settings_.watermark));

  const std::size_t chunk = std::max<std::size_t>(1, settings_.read_chunk_records);
  s.buf.assign(L.record_bytes * chunk, 0);
  s.pending.assign(2 * chunk, ImuSample{});
  write_attr(dir / "buffer/enable", "1");
  s.fd = ::open(s.info.node.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (s.fd < 0) throw HardwareError(s.info.node.string() + ": cannot open IIO device node: " + std::strerror(errno));
}

void IioImu::select_trigger(Stream& s, const IioPart* part) {
  const fs::path& dir = s.info.sysfs_dir;
  // The trigger folder exists only on devices with triggered buffers
  // (industrialio-core.c:2069-2070, industrialio-trigger.c:502-503).
  const fs::path current = dir / "trigger/current_trigger";
  std::error_code ec;
  const bool consumer = fs::exists(current, ec);
  std::string want = settings_.trigger;
  if (want.empty() && part != nullptr && part->data_ready_trigger) {
    // adis_trigger.c:74-76: "%s-dev%d" of the device name and id.
    want = std::string(s.info.name).append("-dev").append(device_number(dir));
  }
  if (want == "none") want.clear();
  const fs::path devices = settings_.sysfs_root / "bus/iio/devices";
  if (!want.empty()) {
    if (!consumer)
      throw HardwareError(current.string() + ": missing: '" + s.info.name + "' takes no trigger, cannot select '" +
                          want + "' (set imu.iio.trigger = \"none\")");
    const std::vector<std::string> found = trigger_names(devices);
    if (std::find(found.begin(), found.end(), want) == found.end())
      throw HardwareError(devices.string() + ": no IIO trigger named '" + want + "' for " + s.info.name +
                          " (triggers found: " + join_list(found) + "); the buffer cannot start without it");
    write_attr(current, want);
    // An unknown name clears the trigger without an error
    // (industrialio-trigger.c:455-473): only the read-back tells.
    if (const std::string now = read_attr(current); now != want)
      throw HardwareError(current.string() + ": reads '" + now + "' after writing '" + want + "'");
  }
  if (consumer) {
    s.info.trigger = read_attr(current);
    if (s.info.trigger.empty()) {
      // The buffer would refuse to start with EINVAL
      // (industrialio-buffer.c:938-955).
      throw HardwareError(current.string() + ": no trigger selected for " + s.info.name +
                          ", the buffer cannot start (triggers found: " + join_list(trigger_names(devices)) +
                          "; set imu.iio.trigger)");
    }
  }
}

double IioImu::full_scale(Stream& s, const IioPart* part, IioQuantity q, const fs::path& file,
                          const std::string& printed) {
  const double sysfs = parse_double(printed, file.string());
  const bool gyro = q == IioQuantity::kGyroX || q == IioQuantity::kGyroY || q == IioQuantity::kGyroZ;
  double used = sysfs;
  if (part != nullptr) {
    const auto table = gyro ? part->gyro_lsb_per_dps : part->accel_lsb_per_g;
    const double unit = gyro ? std::numbers::pi / 180.0 : kIioStandardGravity_m_s2;
    used = iio_full_precision_scale(table, unit, printed);
    if (used == 0.0) {
      std::string expected;
      for (double lsb : table) expected.append(expected.empty() ? "" : ", ").append(format_double(unit / lsb));
      throw HardwareError(file.string() + ": reads '" + printed + "', which matches no range of " + s.info.part + " (" +
                          std::string(part->source) + "; expected, before the kernel's 9-decimal print: " + expected +
                          ")");
    }
  } else if (last_digit(printed) > 1e-5 * sysfs) {
    // A generic driver's scale is used as printed: refuse one printed with
    // too few digits to be right to 1e-5 rather than be silently wrong.
    throw HardwareError(file.string() + ": reads '" + printed + "': too few digits for a usable scale, and '" +
                        s.info.name + "' is no checked part (sensors/iio_parts.hpp)");
  }
  (gyro ? s.info.gyro_scale : s.info.accel_scale) = used;
  (gyro ? s.info.gyro_scale_sysfs : s.info.accel_scale_sysfs) = printed;
  return used;
}

void IioImu::set_sampling_frequency(Stream& s) {
  const fs::path freq = s.info.sysfs_dir / "sampling_frequency";
  const fs::path avail = s.info.sysfs_dir / "sampling_frequency_available";
  std::error_code ec;
  std::string chosen;
  if (settings_.sampling_frequency_hz > 0.0) {
    chosen = format_double(settings_.sampling_frequency_hz);
    if (fs::exists(avail, ec)) {
      // ICM-426xx accept only listed rates and refuse others with EINVAL
      // (inv_icm42600_gyro.c:355-361): pick the nearest listed one, written
      // as the kernel printed it ("%d.%06u" values joined by spaces,
      // industrialio-core.c:777-800).
      std::istringstream in(read_attr(avail));
      std::string token;
      double best_err = std::numeric_limits<double>::infinity();
      while (in >> token) {
        const double hz = parse_double(token, avail.string());
        const double err = std::abs(hz - settings_.sampling_frequency_hz);
        if (err < best_err) {
          best_err = err;
          chosen = token;
        }
      }
      if (!std::isfinite(best_err)) throw HardwareError(avail.string() + ": lists no rate");
    }
    write_attr(freq, chosen);
  }
  // ADIS drivers round to the rates the clock divider gives; pairing uses
  // the real one.
  s.info.sampling_frequency_hz = read_attr_double(freq);
  if (!chosen.empty() && fs::exists(avail, ec) &&
      std::abs(s.info.sampling_frequency_hz - parse_double(chosen, avail.string())) >
          1e-6 * s.info.sampling_frequency_hz)
    throw HardwareError(freq.string() + ": reads " + format_double(s.info.sampling_frequency_hz) + " after writing " +
                        chosen);
}

IioStatus IioImu::pull(Stream& s, short revents, int& error_number) {
  // Read until the kernel has nothing more or our buffer is full.
  for (int guard = 0; guard < 1024 && s.fill < s.buf.size(); ++guard) {
    const ssize_t n = settings_.syscalls.read(s.fd, s.buf.data() + s.fill, s.buf.size() - s.fill);
    if (n > 0) {
      s.fill += static_cast<std::size_t>(n);
      continue;
    }
    if (n == 0) return IioStatus::kVanished;  // writer gone (FIFO) or node torn down
    if (errno == EINTR) continue;
    if (errno == EAGAIN) break;
    if (errno == ENODEV) return IioStatus::kVanished;
    error_number = errno;
    return IioStatus::kReadError;
  }
  if ((revents & (POLLHUP | POLLERR | POLLNVAL)) != 0 && (revents & POLLIN) == 0) return IioStatus::kVanished;
  return IioStatus::kSamples;
}

std::size_t IioImu::decode_into(Stream& s, std::span<ImuSample> out) {
  const std::size_t rb = s.info.layout.record_bytes;
  const std::size_t k = std::min(s.fill / rb, out.size());
  for (std::size_t i = 0; i < k; ++i) decode_iio_record(s.info.layout, s.buf.data() + i * rb, out[i]);
  // Keep the rest, including a partial record, for the next read.
  std::memmove(s.buf.data(), s.buf.data() + k * rb, s.fill - k * rb);
  s.fill -= k * rb;
  return k;
}

std::size_t IioImu::pair(std::span<ImuSample> out) {
  Stream& g = streams_[0];
  Stream& a = streams_[1];
  for (Stream* s : {&g, &a}) {
    const std::size_t space = s->pending.size() - s->pending_count;
    if (space == 0) {
      // No partner for a whole buffer: the other half has stalled. Drop the
      // oldest so reading goes on (and poll does not spin on a full buffer).
      const std::size_t drop = s->pending.size() / 2;
      std::copy(s->pending.begin() + static_cast<std::ptrdiff_t>(drop), s->pending.end(), s->pending.begin());
      s->pending_count -= drop;
      unpaired_ += drop;
    }
    const std::size_t n = decode_into(*s, std::span<ImuSample>(s->pending).subspan(s->pending_count));
    s->pending_count += n;
  }
  std::size_t i = 0, j = 0, produced = 0;
  while (i < g.pending_count && j < a.pending_count && produced < out.size()) {
    const std::int64_t tg = g.pending[i].t_ns, ta = a.pending[j].t_ns;
    // Device timestamps can be anything: an unsigned distance cannot overflow.
    const std::uint64_t dist = tg >= ta ? static_cast<std::uint64_t>(tg) - static_cast<std::uint64_t>(ta)
                                        : static_cast<std::uint64_t>(ta) - static_cast<std::uint64_t>(tg);
    if (dist <= static_cast<std::uint64_t>(pair_tolerance_ns_)) {
      ImuSample& o = out[produced++];
      o = g.pending[i];
      o.accel_m_s2 = a.pending[j].accel_m_s2;
      if (std::isnan(o.temperature_degC)) o.temperature_degC = a.pending[j].temperature_degC;
      ++i;
      ++j;
    } else if (tg < ta) {
      ++i;
      ++unpaired_;
    } else {
      ++j;
      ++unpaired_;
    }
  }
  std::copy(g.pending.begin() + static_cast<std::ptrdiff_t>(i),
            g.pending.begin() + static_cast<std::ptrdiff_t>(g.pending_count), g.pending.begin());
  g.pending_count -= i;
  std::copy(a.pending.begin() + static_cast<std::ptrdiff_t>(j),
            a.pending.begin() + static_cast<std::ptrdiff_t>(a.pending_count), a.pending.begin());
  a.pending_count -= j;
  return produced;
}

std::size_t IioImu::drain(std::span<ImuSample> out) {
  if (streams_.size() == 1) return decode_into(streams_[0], out);
  return pair(out);
}

IioReadResult IioImu::read(std::span<ImuSample> out) {
  IioReadResult r;
  if (out.empty()) return r;
  if ((r.samples = drain(out)) > 0) {
    r.status = IioStatus::kSamples;
    return r;
  }
  std::array<pollfd, 2> pfd{};
  for (std::size_t i = 0; i < streams_.size(); ++i) pfd[i] = {streams_[i].fd, POLLIN, 0};
  const int rc = settings_.syscalls.poll(pfd.data(), static_cast<nfds_t>(streams_.size()), settings_.poll_timeout_ms);
  if (rc < 0 && errno == EINTR) return r;
  if (rc < 0) {
    r.status = IioStatus::kReadError;
    r.error_number = errno;
    return r;
  }
  IioStatus failure = IioStatus::kSamples;
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    // After a timeout every stream is read once, non-blocking: an unbound
    // device never wakes poll (industrialio-buffer.c:283-284), only read()
    // says ENODEV (industrialio-buffer.c:153-154).
    if (rc > 0 && pfd[i].revents == 0) continue;
    const IioStatus st = pull(streams_[i], pfd[i].revents, r.error_number);
    if (st != IioStatus::kSamples && failure == IioStatus::kSamples) {
      failure = st;
      vanished_stream_ = i;
    }
  }
  // Deliver what arrived before a failure; the failure shows on the next call
  // because the node stays closed/at EOF.
  if ((r.samples = drain(out)) > 0) {
    r.status = IioStatus::kSamples;
    return r;
  }
  r.status = failure == IioStatus::kSamples ? IioStatus::kTimeout : failure;
  return r;
}

std::string IioImu::describe(const IioReadResult& r) const {
  const std::string node = streams_[std::min(vanished_stream_, streams_.size() - 1)].info.node.string();
  switch (r.status) {
    case IioStatus::kSamples:
      return std::to_string(r.samples) + " samples";
    case IioStatus::kTimeout:
      return streams_[0].info.node.string() + ": no complete record within " +
             std::to_string(settings_.poll_timeout_ms) + " ms (is the sensor clocked and the buffer enabled?)";
    case IioStatus::kVanished:
      return node + ": IIO device vanished (node closed, driver unbound or sensor unplugged)";
    case IioStatus::kReadError:
      return node + ": read failed: " + std::strerror(r.error_number);
  }
  return {};
}

std::string IioImu::describe_setup() const {
  std::string out;
  for (const Stream& s : streams_) {
    const IioDeviceInfo& d = s.info;
    out.append(out.empty() ? "" : "; ").append(d.name).append(" at ").append(d.sysfs_dir.string());
    out.append(d.part.empty() ? " (generic IIO driver)" : std::string(" (checked part ").append(d.part).append(")"));
    out.append(": trigger ").append(d.trigger.empty() ? std::string("none") : d.trigger);
    out.append(", ").append(format_double(d.sampling_frequency_hz)).append(" Hz");
    const auto scale = [&out](const char* what, double v, const std::string& sysfs, const char* unit) {
      if (v > 0.0) out.append(what).append(format_double(v)).append(unit).append(sysfs).append(")");
    };
    scale(", gyro ", d.gyro_scale, d.gyro_scale_sysfs, " rad/s/LSB (sysfs ");
    scale(", accel ", d.accel_scale, d.accel_scale_sysfs, " m/s^2/LSB (sysfs ");
    out.append(", record ").append(std::to_string(d.layout.record_bytes)).append(" bytes");
  }
  return out;
}

}  // namespace rotahrs::sensors
