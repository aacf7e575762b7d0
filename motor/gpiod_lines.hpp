#pragma once
// libgpiod (v1 C++ API, Debian's 1.6.3) adapters: the stepper driver's
// lines and the quadrature encoder's edge events. Lines are requested in the
// constructor and released by the destructor (and by unwinding if a later
// request fails), so every exit path frees them. libgpiod 1.6 speaks the
// kernel's v1 GPIO uAPI (GPIO_GET_LINEHANDLE_IOCTL / GPIO_GET_LINEEVENT_IOCTL,
// lib/core.c:613, :663); the kernel facts cited are Linux 6.12.122,
// drivers/gpio/gpiolib-cdev.c unless named otherwise.
#include <poll.h>

#include <atomic>
#include <bitset>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <gpiod.hpp>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include "core/samples.hpp"
#include "motor/stepper_lines.hpp"

namespace rotahrs::motor {

struct GpioLineSettings {
  int offset = -1;          // line offset on the chip, or
  std::string name;         // line name (from the device tree); used when offset < 0
  bool active_low = false;  // asserted = electrically low
  GpioBias bias = GpioBias::kAsIs;
  bool wired() const { return offset >= 0 || !name.empty(); }
};

// The libgpiod request flags for a line: active-low and at most one bias
// flag (the kernel refuses two, EINVAL, :133-139 and :2201-2207). libgpiod
// passes them on as GPIOHANDLE_REQUEST_* (lib/core.c:544-562), for event
// requests too (:653-654).
std::bitset<32> request_flags(const GpioLineSettings& s);

struct GpiodStepLinesSettings {
  std::string chip = "gpiochip0";  // chip name, path (/dev/gpiochipN), number or label
  GpioLineSettings step;
  GpioLineSettings direction;
  GpioLineSettings enable;       // optional: unwired = driver always enabled
  GpioLineSettings home_switch;  // optional input
  std::string consumer = "rotahrsd";
};

class GpiodStepLines final : public StepLines {
 public:
  // Throws std::runtime_error naming the chip and line on failure.
  explicit GpiodStepLines(const GpiodStepLinesSettings& settings);
  // De-asserts step and enable, then releases the lines.
  ~GpiodStepLines() override;
  GpiodStepLines(const GpiodStepLines&) = delete;
  GpiodStepLines& operator=(const GpiodStepLines&) = delete;

  // Allocation-free: set through pre-built one-line bulks, since
  // gpiod::line::set_value builds a bulk and a vector on every call
  // (bindings/cxx/line.cpp:153-160); line_bulk::set_values builds its C
  // bulk on the stack (line_bulk.cpp:161-177). Values are logical: the
  // kernel applies active-low (:233-253). They never throw: once the chip
  // is gone every set fails with ENODEV (:211-214), libgpiod throws
  // (line_bulk.cpp:174-176) and the first errno is kept in line_error();
  // later sets do nothing.
  void set_enable(bool asserted) noexcept override;
  void set_direction(bool asserted) noexcept override;
  void set_step(bool asserted) noexcept override;
  bool has_home_switch() const override { return static_cast<bool>(home_); }
  // Setup-time only (homing): line::get_value allocates (line.cpp:144-151).
  bool home_switch_active() override;
  int line_error() const override { return line_errno_.load(std::memory_order_relaxed); }

 private:
  // Owns one requested line; releasing in the destructor.
  struct Owned {
    gpiod::line line;
    gpiod::line_bulk bulk;
    Owned() = default;
    Owned(const Owned&) = delete;
    Owned& operator=(const Owned&) = delete;
    ~Owned();
    explicit operator bool() const { return static_cast<bool>(line); }
  };
  void request(Owned& o, const GpioLineSettings& s, const char* role, bool output);
  void set(Owned& o, bool asserted) noexcept;

  std::atomic<int> line_errno_{0};
  GpiodStepLinesSettings settings_;
  gpiod::chip chip_;
  Owned step_, direction_, enable_, home_;
  const std::vector<int> high_{1};
  const std::vector<int> low_{0};
};

struct GpiodQuadratureSettings {
  std::string chip = "gpiochip0";
  GpioLineSettings a;
  GpioLineSettings b;
  std::string consumer = "rotahrsd";
};

// Edge events of the A and B lines, requested for both edges (the v1
// uAPI's GPIOEVENT_REQUEST_BOTH_EDGES, lib/core.c:660-661). What the kernel
// gives, v1 (6.12.122):
// - timestamps are CLOCK_MONOTONIC, taken in the hard interrupt
//   (ktime_get_ns, :2152-2163, or in the thread for nested interrupts,
//   :2117-2120); the realtime and HTE clocks are v2-only flags (:718-727);
// - with both edges requested the event's rising/falling is the line's
//   level read in the IRQ thread (:2122-2131), not the edge that fired, so
//   a bounce faster than the thread shows as two events of one kind (the
//   decoder counts them as dropped edges);
// - each line queues at most 16 events; more are dropped silently
//   (:1923, :2142-2147) and libgpiod reads at most 16 at once
//   (lib/core.c:1105-1117): drain each line within 16 edges;
// - the chip's removal makes poll() report POLLHUP | POLLERR (:1937-1940)
//   and read() ENODEV (:1977-1978): read() throws then.
class GpiodQuadratureEdges {
 public:
  explicit GpiodQuadratureEdges(const GpiodQuadratureSettings& settings);
  ~GpiodQuadratureEdges();
  GpiodQuadratureEdges(const GpiodQuadratureEdges&) = delete;
  GpiodQuadratureEdges& operator=(const GpiodQuadratureEdges&) = delete;

  bool a_level() const;
  bool b_level() const;
  // Waits up to timeout_ms, then reads pending events into out in time
  // order; returns how many. Throws std::system_error if a read fails or
  // the chip is gone.
  std::size_t read(std::span<EdgeEvent> out, int timeout_ms);

 private:
  gpiod::chip chip_;
  gpiod::line a_, b_;
};

// The poll-and-read loop of GpiodQuadratureEdges::read on two event
// descriptors (A, B): read_one(i) reads one queued event of line i. Without
// allocation. Throws std::system_error when poll() fails or reports
// POLLHUP, POLLERR or POLLNVAL on a line, which would otherwise wake it at
// once, forever, with nothing to read.
template <class ReadOne>
std::size_t drain_edge_fds(const int (&fds)[2], std::span<EdgeEvent> out, int timeout_ms, ReadOne&& read_one) {
  pollfd pfd[2] = {{fds[0], POLLIN, 0}, {fds[1], POLLIN, 0}};
  std::size_t n = 0;
  int wait_ms = timeout_ms;
  while (n < out.size()) {
    const int rc = ::poll(pfd, 2, wait_ms);
    if (rc < 0 && errno == EINTR) continue;
    if (rc < 0) throw std::system_error(errno, std::generic_category(), "encoder edge poll");
    if (rc == 0) break;
    wait_ms = 0;  // after the first batch, take only what is already queued
    for (int i = 0; i < 2; ++i) {
      if ((pfd[i].revents & (POLLHUP | POLLERR | POLLNVAL)) != 0 && (pfd[i].revents & POLLIN) == 0)
        throw std::system_error(ENODEV, std::generic_category(),
                                i == 0 ? "encoder A line gone" : "encoder B line gone");
    }
    for (int i = 0; i < 2 && n < out.size(); ++i) {
      if ((pfd[i].revents & POLLIN) != 0) out[n++] = read_one(i);
    }
  }
  return n;
}

}  // namespace rotahrs::motor
