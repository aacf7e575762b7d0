// Encoders: x4 quadrature decoding from synthetic edge streams (clean,
// bouncing, with dropped edges), the counter subsystem through sysfs trees
// built from the kernel drivers (tests/hardware/kernel_counter.hpp), and
// counts to angle.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cerrno>
#include <string>
#include <vector>

#include "sensors/encoder_counter.hpp"
#include "sensors/encoder_quadrature.hpp"
#include "sensors/encoder_scale.hpp"
#include "sensors/iio_sysfs.hpp"
#include "tests/hardware/kernel_counter.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs::sensors;
using rotahrs::testing::TempTree;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The edges of an ideal encoder turning through `counts` x4 counts (sign =
// direction) from A = B = 0, one edge every period_ns. Forward: A rises,
// B rises, A falls, B falls.
std::vector<EdgeEvent> quadrature_stream(long counts, std::int64_t t0_ns, std::int64_t period_ns, bool& a, bool& b) {
  std::vector<EdgeEvent> ev;
  std::int64_t t = t0_ns;
  for (long i = 0; i < std::labs(counts); ++i) {
    t += period_ns;
    // Forward moves the line whose change makes A lead: A if A == B, else B.
    const bool move_a = counts > 0 ? (a == b) : (a != b);
    if (move_a) {
      a = !a;
      ev.push_back({t, QuadLine::kA, a});
    } else {
      b = !b;
      ev.push_back({t, QuadLine::kB, b});
    }
  }
  return ev;
}

}  // namespace

TEST(Quadrature, CleanStreamCountsExactly) {
  bool a = false, b = false;
  QuadratureDecoder dec(a, b);
  const EncoderScale scale{4096.0, 0, +1};
  // +10 000 counts, -2 500, +123: every intermediate count must be exact.
  long expected = 0;
  std::int64_t t = 0;
  for (long leg : {10'000L, -2'500L, 123L}) {
    for (const EdgeEvent& e : quadrature_stream(leg, t, 50'000, a, b)) {
      dec.on_edge(e);
      expected += leg > 0 ? 1 : -1;
      ASSERT_EQ(dec.count(), expected);
      t = e.t_ns;
    }
  }
  EXPECT_EQ(dec.count(), 7'623);
  EXPECT_FALSE(dec.count_suspect());
  EXPECT_EQ(dec.stats().edges, 12'623u);
  EXPECT_EQ(dec.stats().bounces, 0u);
  EXPECT_DOUBLE_EQ(scale.angle_rad(dec.count()), 7'623.0 * 2.0 * kPi / 4096.0);
}

TEST(Quadrature, BouncesDecodeExactly) {
  bool a = false, b = false;
  const std::vector<EdgeEvent> clean = quadrature_stream(4'000, 0, 100'000, a, b);
  std::vector<EdgeEvent> bouncy;
  int bounces = 0;
  for (std::size_t i = 0; i < clean.size(); ++i) {
    bouncy.push_back(clean[i]);
    if (i % 7 == 3) {
      // Contact chatter: the edge undone and redone within microseconds.
      EdgeEvent back = clean[i];
      back.rising = !back.rising;
      back.t_ns += 2'000;
      EdgeEvent again = clean[i];
      again.t_ns += 4'000;
      bouncy.push_back(back);
      bouncy.push_back(again);
      bounces += 2;
    }
  }
  QuadratureDecoder dec(false, false);
  for (const EdgeEvent& e : bouncy) dec.on_edge(e);
  EXPECT_EQ(dec.count(), 4'000);
  EXPECT_EQ(dec.stats().bounces, static_cast<std::uint64_t>(bounces));
  EXPECT_EQ(dec.stats().dropped_edges, 0u);
}

TEST(Quadrature, BounceWithALostEdgeIsReportedAndStillExact) {
  bool a = false, b = false;
  std::vector<EdgeEvent> ev = quadrature_stream(400, 0, 100'000, a, b);
  // A bounce the kernel saw only half of: the undoing edge is lost, the
  // redo arrives as a second edge in the same direction.
  std::vector<EdgeEvent> out;
  int lost = 0;
  for (std::size_t i = 0; i < ev.size(); ++i) {
    out.push_back(ev[i]);
    if (i % 50 == 10) {
      EdgeEvent again = ev[i];
      again.t_ns += 3'000;
      out.push_back(again);
      ++lost;
    }
  }
  QuadratureDecoder dec(false, false);
  for (const EdgeEvent& e : out) dec.on_edge(e);
  EXPECT_EQ(dec.count(), 400);
  EXPECT_EQ(dec.stats().dropped_edges, static_cast<std::uint64_t>(lost));
  EXPECT_TRUE(dec.count_suspect());
}

TEST(Quadrature, DroppedEdgesAreReported) {
  bool a = false, b = false;
  const std::vector<EdgeEvent> ev = quadrature_stream(2'000, 0, 100'000, a, b);
  QuadratureDecoder clean(false, false), corrupt(false, false);
  int dropped = 0;
  for (std::size_t i = 0; i < ev.size(); ++i) {
    clean.on_edge(ev[i]);
    // Lose one edge in 200, always an A edge (as an overloaded handler would).
    if (i % 200 == 100 && ev[i].line == QuadLine::kA) {
      ++dropped;
      continue;
    }
    corrupt.on_edge(ev[i]);
  }
  ASSERT_GT(dropped, 0);
  EXPECT_EQ(clean.count(), 2'000);
  EXPECT_FALSE(clean.count_suspect());
  // Each lost A edge shows when A's next edge arrives at the level it has.
  EXPECT_EQ(corrupt.stats().dropped_edges, static_cast<std::uint64_t>(dropped));
  EXPECT_TRUE(corrupt.count_suspect());
  EXPECT_NE(corrupt.count(), 2'000);  // and the count really is off
}

TEST(Quadrature, SampledLevelsDetectImpossibleTransitions) {
  QuadratureDecoder dec(false, false);
  dec.on_levels(1, true, false);   // +1
  dec.on_levels(2, true, true);    // +1
  dec.on_levels(3, false, false);  // both changed: a sample was missed
  dec.on_levels(4, false, true);   // -1
  EXPECT_EQ(dec.count(), 1);
  EXPECT_EQ(dec.stats().impossible_transitions, 1u);
  EXPECT_TRUE(dec.count_suspect());
}

TEST(EncoderScale, CountsToAngleWithOffsetAndDirection) {
  const EncoderScale s{8192.0, 100, -1};
  EXPECT_DOUBLE_EQ(s.angle_rad(100), 0.0);
  EXPECT_DOUBLE_EQ(s.angle_rad(100 + 2048), -kPi / 2);
  EXPECT_DOUBLE_EQ(s.angle_rad(100 - 4096), kPi);
  EXPECT_EQ(s.count_at(-kPi / 2), 100 + 2048);
  const EncoderScale open = open_loop_scale(200.0 * 16 * 3.0);
  EXPECT_DOUBLE_EQ(open.angle_rad(4800), kPi);
}

namespace kc = rotahrs::testing::kernel;

namespace {

const std::string kCount0 = "sys/bus/counter/devices/counter0/count0/";

CounterEncoderSettings counter_settings(const TempTree& t) {
  CounterEncoderSettings s;
  s.sysfs_root = t.root() / "sys";
  return s;
}

std::string error_of(const CounterEncoderSettings& s) {
  try {
    CounterEncoder enc(s);
  } catch (const HardwareError& e) {
    return e.what();
  }
  return "no error";
}

void set_count(const TempTree& t, const std::string& dir, std::uint64_t v) { t.write(dir + "count", kc::u64_attr(v)); }

}  // namespace

TEST(CounterEncoder, TiEqepIsSetToX4AndEnabledAndUnwrapsThroughQposmax) {
  TempTree t;
  kc::make_counter(t, kc::ti_eqep(999), 10);  // QPOSMAX 999: counts 0 ... 999
  CounterEncoderSettings s = counter_settings(t);
  s.scale = {1000.0, 0, +1};
  CounterEncoder enc(s);
  EXPECT_EQ(t.read(kCount0 + "function"), "quadrature x4");  // written over the probe's "increase"
  EXPECT_EQ(t.read(kCount0 + "enable"), "1");                // PHEN was clear after probe
  EXPECT_EQ(enc.ceiling(), 999u);
  CounterRead r = enc.read();
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.count, 10);
  set_count(t, kCount0, 990);  // 10 -> 990: backwards through zero by 20
  r = enc.read();
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.count, -10);
  set_count(t, kCount0, 5);  // forwards through zero by 15
  r = enc.read();
  EXPECT_EQ(r.count, 5);
  EXPECT_DOUBLE_EQ(enc.angle_rad(r.count), 5.0 * 2.0 * kPi / 1000.0);
  set_count(t, kCount0, 999);  // the ceiling itself is a count (ti-eqep.c:147-149 refuses only above)
  r = enc.read();
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.count, -1);
  t.write(kCount0 + "count", "12x\n");
  r = enc.read();
  EXPECT_FALSE(r.ok);
  EXPECT_NE(enc.describe(r).find("counter0/count0/count"), std::string::npos) << enc.describe(r);
  set_count(t, kCount0, 1000);  // above the ceiling
  EXPECT_FALSE(enc.read().ok);
}

TEST(CounterEncoder, Quad8WrapsAt24BitsBothWays) {
  // 104-quad-8 in normal mode: ceiling LS7267_CNTR_MAX = 2^24 - 1, so the
  // count wraps modulo 2^24.
  TempTree t;
  const std::string d = kc::make_counter(t, kc::quad8(1), 0xFFFFFF, 0, 1);
  CounterEncoderSettings s = counter_settings(t);
  s.count_index = 1;
  CounterEncoder enc(s);
  EXPECT_EQ(enc.ceiling(), 16'777'215u);
  EXPECT_EQ(enc.read().count, -1);  // the first value above half the range wrapped from 0
  set_count(t, d, 9);               // forwards through zero: 2^24 - 1 -> 9 is +10
  EXPECT_EQ(enc.read().count, 9);
  set_count(t, d, 16'777'205);  // backwards through zero by 20
  EXPECT_EQ(enc.read().count, -11);
  set_count(t, d, 8'388'597);  // just under half a wrap forwards: +8 388 608
  EXPECT_EQ(enc.read().count, 8'388'597);
}

TEST(CounterEncoder, FirstValueAboveHalfTheRangeIsNegativeWithoutACeiling) {
  TempTree t;
  kc::CounterCount c = kc::ti_eqep();
  c.has_ceiling = false;                                  // then the count is a plain u64 ("%llu", counter-sysfs.c:326)
  kc::make_counter(t, c, 18'446'744'073'709'551'606ULL);  // 2^64 - 10
  CounterEncoderSettings s = counter_settings(t);
  s.function.clear();
  CounterEncoder enc(s);
  EXPECT_EQ(t.read(kCount0 + "function"), "increase");  // left alone
  EXPECT_EQ(enc.read().count, -10);
}

TEST(CounterEncoder, AFunctionTheCounterDoesNotOfferIsRefusedListingThoseItDoes) {
  TempTree t;
  kc::make_counter(t, kc::ti_eqep(), 0);
  CounterEncoderSettings s = counter_settings(t);
  s.function = "quadrature x2 a";  // not in ti-eqep's list: the kernel says EINVAL
  EXPECT_NE(error_of(s).find("count0/function_available: function 'quadrature x2 a' is not offered "
                             "(offered: quadrature x4, pulse-direction, increase, decrease)"),
            std::string::npos)
      << error_of(s);
  EXPECT_EQ(t.read(kCount0 + "function"), "increase");  // not written
}

TEST(CounterEncoder, IntelQepsReadOnlyFunctionIsNotWritten) {
  // intel-qep has no function_write: the file is 0444 and the kernel refuses
  // to open it for writing, root included. Run where permissions hold.
  TempTree t;
  kc::make_counter(t, kc::intel_qep(), 42);
  ::chmod((t.root() / kCount0 / "enable").c_str(), 0666);  // 0644 in sysfs; writable here for the unprivileged child
  const std::string out = rotahrs::testing::run_unprivileged([&] {
    CounterEncoder enc(counter_settings(t));
    return enc.describe(enc.read());
  });
  EXPECT_NE(out.find("count0/count: count 42"), std::string::npos) << out;
  EXPECT_EQ(t.read(kCount0 + "enable"), "1");  // off after probe, enabled
}

TEST(CounterEncoder, X4WithASynapseNotOnBothEdgesIsRefused) {
  TempTree t;
  kc::CounterCount c = kc::quad8(0);
  c.synapses[1].action = kc::kRisingEdge;  // B on rising edges only: not what the ABI says x4 is
  kc::make_counter(t, c, 0);
  const std::string e = error_of(counter_settings(t));
  EXPECT_NE(e.find("count0/signal1_action: reads 'rising edge'"), std::string::npos) << e;
  EXPECT_NE(e.find("'both edges'"), std::string::npos) << e;
}

TEST(CounterEncoder, Stm32TimersClockAndSpareChannelsAreNotTheQuadraturePair) {
  // stm32-timer-cnt.c:578-604: five synapses, Channel 1, 2, Clock, 3, 4; in x4
  // only channels 1 and 2 count both edges, the rest read none (:387-393).
  TempTree t;
  const std::vector<kc::SynapseAction> acts = {kc::kNone, kc::kBothEdges};
  kc::CounterCount c = kc::ti_eqep(65535);
  c.name = "STM32 Timer Counter";
  c.functions = {kc::kIncrease, kc::kX2A, kc::kX2B, kc::kX4};  // :52-57
  c.function = kc::kX4;
  c.synapses = {{0, kc::kBothEdges, acts},
                {1, kc::kBothEdges, acts},
                {2, kc::kNone, {kc::kRisingEdge}},  // clock actions :344-346
                {3, kc::kNone, acts},
                {4, kc::kNone, acts}};
  kc::make_counter(t, c, 7);
  CounterEncoder enc(counter_settings(t));
  EXPECT_EQ(enc.read().count, 7);
}

TEST(CounterEncoder, CountModesThatDoNotWrapAreRefused) {
  for (const kc::CountMode m : {kc::kRangeLimit, kc::kNonRecycle}) {
    TempTree t;
    kc::make_counter(t, kc::quad8(0, m), 0);
    const std::string e = error_of(counter_settings(t));
    EXPECT_NE(e.find("count0/count_mode: count mode '" + std::string(kc::kCountModeStr[m]) + "'"), std::string::npos)
        << e;
  }
  TempTree t;
  kc::make_counter(t, kc::quad8(0, kc::kModuloN), 0);
  EXPECT_EQ(error_of(counter_settings(t)), "no error");
}

TEST(CounterEncoder, AnUnsetQposmaxIsRefusedUnlessTheCeilingIsConfigured) {
  TempTree t;
  kc::make_counter(t, kc::ti_eqep(0), 0);  // the probe never writes QPOSMAX
  CounterEncoderSettings s = counter_settings(t);
  const std::string e = error_of(s);
  EXPECT_NE(e.find("count0/ceiling: ceiling 0"), std::string::npos) << e;
  s.ceiling = 4095;
  CounterEncoder enc(s);
  EXPECT_EQ(t.read(kCount0 + "ceiling"), "4095");
  EXPECT_EQ(enc.ceiling(), 4095u);
  EXPECT_EQ(t.read(kCount0 + "enable"), "1");
}

TEST(CounterEncoder, ACeilingIsSetOnAnEnabledIntelQepAndItIsEnabledAgain) {
  TempTree t;
  kc::CounterCount c = kc::intel_qep();
  c.enabled = true;  // intel-qep.c:197-200: EBUSY for a ceiling write now
  kc::make_counter(t, c, 3);
  CounterEncoderSettings s = counter_settings(t);
  s.ceiling = 8191;
  CounterEncoder enc(s);
  EXPECT_EQ(t.read(kCount0 + "ceiling"), "8191");
  EXPECT_EQ(t.read(kCount0 + "enable"), "1");
  EXPECT_EQ(enc.read().count, 3);
}

namespace {
bool g_unbound = false;
// The kernel after an unbind: the open attribute reads ENODEV
// (fs/kernfs/file.c:179-180).
ssize_t unbindable_pread(int fd, void* buf, std::size_t n, off_t off) {
  if (g_unbound) {
    errno = ENODEV;
    return -1;
  }
  return ::pread(fd, buf, n, off);
}
}  // namespace

TEST(CounterEncoder, UnbindReadsEnodevAndNamesTheFile) {
  TempTree t;
  kc::make_counter(t, kc::ti_eqep(), 5);
  CounterEncoderSettings s = counter_settings(t);
  s.syscalls.pread = unbindable_pread;
  g_unbound = false;
  CounterEncoder enc(s);
  EXPECT_TRUE(enc.read().ok);
  g_unbound = true;
  const CounterRead r = enc.read();
  g_unbound = false;
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error_number, ENODEV);
  EXPECT_NE(enc.describe(r).find("counter0/count0/count: counter vanished"), std::string::npos) << enc.describe(r);
}

TEST(CounterEncoder, MissingCounterNamesThePath) {
  TempTree t;
  CounterEncoderSettings s = counter_settings(t);
  s.counter = "counter3";
  EXPECT_NE(error_of(s).find("bus/counter/devices/counter3/count0"), std::string::npos) << error_of(s);
}
