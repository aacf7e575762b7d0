#include "motor/gpiod_lines.hpp"

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <system_error>

namespace rotahrs::motor {

std::bitset<32> request_flags(const GpioLineSettings& s) {
  std::bitset<32> f = s.active_low ? gpiod::line_request::FLAG_ACTIVE_LOW : std::bitset<32>{};
  switch (s.bias) {
    case GpioBias::kAsIs:
      break;
    case GpioBias::kDisable:
      f |= gpiod::line_request::FLAG_BIAS_DISABLE;
      break;
    case GpioBias::kPullUp:
      f |= gpiod::line_request::FLAG_BIAS_PULL_UP;
      break;
    case GpioBias::kPullDown:
      f |= gpiod::line_request::FLAG_BIAS_PULL_DOWN;
      break;
  }
  return f;
}

namespace {

gpiod::chip open_chip(const std::string& chip) {
  try {
    return gpiod::chip(chip, gpiod::chip::OPEN_LOOKUP);
  } catch (const std::exception& e) {
    throw std::runtime_error("gpio chip '" + chip + "': cannot open: " + e.what());
  }
}

std::string line_label(const std::string& chip, const GpioLineSettings& s, const char* role) {
  return std::string(role) + " line " + (s.offset >= 0 ? std::to_string(s.offset) : "'" + s.name + "'") + " on " + chip;
}

// By offset, or by name: the first line of this chip whose name matches
// exactly (lib/helpers.c:139-160); a name on no line is an empty line object,
// not an error (bindings/cxx/chip.cpp:125-134), an offset past the last line
// std::out_of_range (:112-116).
gpiod::line find(const gpiod::chip& chip, const std::string& chip_name, const GpioLineSettings& s, const char* role) {
  gpiod::line line;
  try {
    line = s.offset >= 0 ? chip.get_line(static_cast<unsigned>(s.offset)) : chip.find_line(s.name);
  } catch (const std::exception& e) {
    throw std::runtime_error(line_label(chip_name, s, role) + ": " + e.what());
  }
  if (!line) throw std::runtime_error(line_label(chip_name, s, role) + ": no such line");
  return line;
}

// Outputs start at logical 0 = de-asserted: v1 default values are logical
// (linehandle_create, :360-362, through gpiod_direction_output, which
// inverts active-low lines, gpiolib.c:2862), so an active-low ENABLE starts
// high, the driver disabled.
void request_line(const gpiod::line& line, const std::string& chip_name, const GpioLineSettings& s, const char* role,
                  const std::string& consumer, int type) {
  try {
    line.request({consumer, type, request_flags(s)}, 0);
  } catch (const std::exception& e) {
    // EBUSY is the usual cause: another process (or a kernel driver) holds it.
    throw std::runtime_error(line_label(chip_name, s, role) + ": request failed: " + e.what());
  }
}

}  // namespace

GpiodStepLines::Owned::~Owned() {
  if (line) {
    try {
      line.release();
    } catch (...) {
      // Releasing only fails if the chip is gone, which frees the line too.
    }
  }
}

void GpiodStepLines::request(Owned& o, const GpioLineSettings& s, const char* role, bool output) {
  gpiod::line line = find(chip_, settings_.chip, s, role);
  request_line(line, settings_.chip, s, role, settings_.consumer,
               output ? gpiod::line_request::DIRECTION_OUTPUT : gpiod::line_request::DIRECTION_INPUT);
  o.line = line;
  o.bulk = gpiod::line_bulk({line});
}

GpiodStepLines::GpiodStepLines(const GpiodStepLinesSettings& settings)
    : settings_(settings), chip_(open_chip(settings.chip)) {
  if (!settings_.step.wired() || !settings_.direction.wired()) {
    throw std::invalid_argument("gpio chip '" + settings_.chip + "': step and direction lines must be configured");
  }
  // Members already requested are released by their destructors if a later
  // request throws.
  request(step_, settings_.step, "step", true);
  request(direction_, settings_.direction, "direction", true);
  if (settings_.enable.wired()) request(enable_, settings_.enable, "enable", true);
  if (settings_.home_switch.wired()) request(home_, settings_.home_switch, "home switch", false);
}

// What a released line does is the chip's: gpiolib calls the chip's free()
// and clears the request's flags, active-low and bias included, but leaves
// the direction (gpiolib.c:2425-2459). A real output keeps driving its last
// (de-asserted) level; a gpio-sim line returns to its pull (gpio-sim.c:219-228).
GpiodStepLines::~GpiodStepLines() {
  set_step(false);
  set_enable(false);
}

void GpiodStepLines::set(Owned& o, bool asserted) noexcept {
  if (line_errno_.load(std::memory_order_relaxed) != 0) return;
  try {
    o.bulk.set_values(asserted ? high_ : low_);
  } catch (const std::system_error& e) {
    line_errno_.store(e.code().value() != 0 ? e.code().value() : EIO, std::memory_order_relaxed);
  } catch (...) {
    line_errno_.store(EIO, std::memory_order_relaxed);
  }
}

void GpiodStepLines::set_enable(bool asserted) noexcept {
  if (enable_) set(enable_, asserted);
}
void GpiodStepLines::set_direction(bool asserted) noexcept { set(direction_, asserted); }
void GpiodStepLines::set_step(bool asserted) noexcept { set(step_, asserted); }
bool GpiodStepLines::home_switch_active() { return home_ && home_.line.get_value() != 0; }

GpiodQuadratureEdges::GpiodQuadratureEdges(const GpiodQuadratureSettings& s) : chip_(open_chip(s.chip)) {
  a_ = find(chip_, s.chip, s.a, "encoder A");
  b_ = find(chip_, s.chip, s.b, "encoder B");
  request_line(a_, s.chip, s.a, "encoder A", s.consumer, gpiod::line_request::EVENT_BOTH_EDGES);
  try {
    request_line(b_, s.chip, s.b, "encoder B", s.consumer, gpiod::line_request::EVENT_BOTH_EDGES);
  } catch (...) {
    a_.release();
    throw;
  }
}

GpiodQuadratureEdges::~GpiodQuadratureEdges() {
  for (gpiod::line* l : {&a_, &b_}) {
    try {
      l->release();
    } catch (...) {
      // The chip is gone; so is the request.
    }
  }
}

bool GpiodQuadratureEdges::a_level() const { return a_.get_value() != 0; }
bool GpiodQuadratureEdges::b_level() const { return b_.get_value() != 0; }

std::size_t GpiodQuadratureEdges::read(std::span<EdgeEvent> out, int timeout_ms) {
  // poll() on the two event descriptors directly: line_bulk::event_wait
  // allocates a bulk per call.
  const int fds[2] = {a_.event_get_fd(), b_.event_get_fd()};
  const std::size_t n = drain_edge_fds(fds, out, timeout_ms, [this](int i) {
    const gpiod::line_event ev = (i == 0 ? a_ : b_).event_read();
    return EdgeEvent{static_cast<std::int64_t>(ev.timestamp.count()), i == 0 ? QuadLine::kA : QuadLine::kB,
                     ev.event_type == gpiod::line_event::RISING_EDGE};
  });
  // The two lines queue separately; the decoder needs one time order.
  std::sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n),
            [](const EdgeEvent& x, const EdgeEvent& y) { return x.t_ns < y.t_ns; });
  return n;
}

}  // namespace rotahrs::motor
