// The libgpiod v1 adapter's facts that need no chip: the request flags it
// passes (checked against libgpiod 1.6.3 and the kernel's v1 rules), that
// the real-time sets cannot throw, and the edge drain on descriptors that
// behave as the kernel's line-event files do (pipes: data, then hang-up).
// What only a chip shows is in test_gpiosim.cpp and docs/hardware.md.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <system_error>
#include <utility>

#include "motor/gpiod_lines.hpp"

using namespace rotahrs::motor;
using rotahrs::EdgeEvent;
using rotahrs::QuadLine;

static_assert(noexcept(std::declval<GpiodStepLines&>().set_step(true)), "set_step runs in the motor thread");
static_assert(noexcept(std::declval<GpiodStepLines&>().set_direction(true)), "set_direction runs in the motor thread");
static_assert(noexcept(std::declval<GpiodStepLines&>().set_enable(true)), "set_enable runs in the motor thread");

TEST(GpiodLines, RequestFlagsAreActiveLowAndAtMostOneBias) {
  // libgpiod lib/core.c:544-562 turns each into its GPIOHANDLE_REQUEST_*
  // flag; the kernel refuses two bias flags (gpiolib-cdev.c:133-139, and for
  // event requests :2201-2207, Linux 6.12.122).
  using R = gpiod::line_request;
  GpioLineSettings s;
  EXPECT_EQ(request_flags(s), std::bitset<32>{});  // as-is: no bias flag, gpiolib leaves the pull
  s.active_low = true;
  EXPECT_EQ(request_flags(s), R::FLAG_ACTIVE_LOW);
  const std::array<std::pair<GpioBias, std::bitset<32>>, 3> biases = {{{GpioBias::kDisable, R::FLAG_BIAS_DISABLE},
                                                                       {GpioBias::kPullUp, R::FLAG_BIAS_PULL_UP},
                                                                       {GpioBias::kPullDown, R::FLAG_BIAS_PULL_DOWN}}};
  const std::bitset<32> all_bias = R::FLAG_BIAS_DISABLE | R::FLAG_BIAS_PULL_UP | R::FLAG_BIAS_PULL_DOWN;
  for (const auto& [bias, flag] : biases) {
    s.bias = bias;
    EXPECT_EQ(request_flags(s), R::FLAG_ACTIVE_LOW | flag);
    EXPECT_EQ((request_flags(s) & all_bias).count(), 1u);
    EXPECT_FALSE((request_flags(s) & (R::FLAG_OPEN_DRAIN | R::FLAG_OPEN_SOURCE)).any());  // push-pull outputs
  }
}

namespace {
struct Pipe {
  int fd[2] = {-1, -1};
  Pipe() {
    if (::pipe(fd) != 0) throw std::system_error(errno, std::generic_category(), "pipe");
  }
  ~Pipe() {
    for (int f : fd)
      if (f >= 0) ::close(f);
  }
  void put(char c) const { ASSERT_EQ(::write(fd[1], &c, 1), 1); }
  void hang_up() {
    ::close(fd[1]);
    fd[1] = -1;
  }
};
}  // namespace

TEST(GpiodLines, EdgeDrainReadsWhatIsQueuedOnBothLines) {
  Pipe a, b;
  a.put('r');
  b.put('r');
  a.put('f');
  std::array<EdgeEvent, 8> out{};
  std::int64_t t = 0;
  const int fds[2] = {a.fd[0], b.fd[0]};
  const std::size_t n = drain_edge_fds(fds, out, 0, [&](int i) {
    char c = 0;
    EXPECT_EQ(::read(fds[i], &c, 1), 1);
    return EdgeEvent{++t, i == 0 ? QuadLine::kA : QuadLine::kB, c == 'r'};
  });
  EXPECT_EQ(n, 3u);
  std::size_t on_a = 0;
  for (std::size_t k = 0; k < n; ++k) on_a += out[k].line == QuadLine::kA ? 1 : 0;
  EXPECT_EQ(on_a, 2u);
}

TEST(GpiodLines, EdgeDrainThrowsWhenALineHangsUpInsteadOfSpinning) {
  // A removed chip's event file polls EPOLLHUP | EPOLLERR with nothing to read
  // (gpiolib-cdev.c:1937-1940): poll() returns at once, every time.
  Pipe a, b;
  a.put('r');
  a.hang_up();  // the queued event first, then the hang-up
  std::array<EdgeEvent, 8> out{};
  const int fds[2] = {a.fd[0], b.fd[0]};
  int reads = 0;
  try {
    drain_edge_fds(fds, out, 0, [&](int i) {
      char c = 0;
      EXPECT_EQ(::read(fds[i], &c, 1), 1);
      ++reads;
      return EdgeEvent{1, QuadLine::kA, true};
    });
    FAIL() << "no error";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code().value(), ENODEV);
    EXPECT_NE(std::string(e.what()).find("encoder A line gone"), std::string::npos) << e.what();
  }
  EXPECT_EQ(reads, 1);
}
