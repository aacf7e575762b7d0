#pragma once
// Counter-subsystem sysfs trees as the Linux drivers present them, written
// from the kernel source, not from rotahrs: Debian linux-source-6.12
// (6.12.122). Each fact cites the file and line it comes from; paths are
// under drivers/counter/ unless they start otherwise.
#include <sys/stat.h>

#include <cstdint>
#include <string>
#include <vector>

#include "tests/hardware/temp_tree.hpp"

namespace rotahrs::testing::kernel {

// counter-sysfs.c:59-68 counter_function_str, indexed by
// enum counter_function (include/linux/counter.h).
enum CounterFunction { kIncrease, kDecrease, kPulseDirection, kX1A, kX1B, kX2A, kX2B, kX4 };
inline const char* const kCounterFunctionStr[] = {"increase",        "decrease",        "pulse-direction",
                                                  "quadrature x1 a", "quadrature x1 b", "quadrature x2 a",
                                                  "quadrature x2 b", "quadrature x4"};
// counter-sysfs.c:75-80 counter_synapse_action_str.
enum SynapseAction { kNone, kRisingEdge, kFallingEdge, kBothEdges };
inline const char* const kSynapseActionStr[] = {"none", "rising edge", "falling edge", "both edges"};
// counter-sysfs.c:87-98 counter_count_mode_str (the first four).
enum CountMode { kNormal, kRangeLimit, kNonRecycle, kModuloN };
inline const char* const kCountModeStr[] = {"normal", "range limit", "non-recycle", "modulo-n"};

// counter-sysfs.c:326 (and :440): u64 attributes print "%llu\n".
inline std::string u64_attr(std::uint64_t v) { return std::to_string(v) + "\n"; }
// counter-sysfs.c:129-133: booleans print "%u\n" of !!data.
inline std::string bool_attr(bool v) { return v ? "1\n" : "0\n"; }
// counter-sysfs.c:204, :208, :214: enums print "%s\n" of their string.
inline std::string str_attr(const char* s) { return std::string(s) + "\n"; }
// counter-sysfs.c:479-490 enums_available_show: "%s\n" per entry.
template <class E>
std::string available_attr(const std::vector<E>& list, const char* const strs[]) {
  std::string s;
  for (E e : list) s += str_attr(strs[e]);
  return s;
}

struct CounterSynapse {
  unsigned signal;                     // index of the device's signal: signal<this>_action (counter-sysfs.c:907-909)
  SynapseAction action;                // what action_read gives in the driver's current function
  std::vector<SynapseAction> actions;  // the synapse's actions_list (signal<Z>_action_available, :518-521)
};

// One countY of a driver, as probed.
struct CounterCount {
  const char* name;  // count->name (countY/name, counter-sysfs.c:958, :677)
  std::vector<CounterFunction> functions;
  CounterFunction function;
  bool function_writable;  // ops->function_write set (mode 0200 added, counter-sysfs.c:613-616)
  std::vector<CounterSynapse> synapses;
  bool has_ceiling;
  std::uint64_t ceiling;
  bool has_enable;
  bool enabled;
  bool has_count_mode;
  CountMode count_mode;
  bool has_floor;
};

// ti-eqep.c: functions :389-394 (x4, pulse-direction, increase, decrease),
// writable (:313), probe leaves "increase" here; synapses QEPA = signal0,
// QEPB = signal1 (:378-387, :402-413), action list :396-400; ceiling =
// QPOSMAX and enable = QEPCTL.PHEN (:371-376), neither set by the probe
// (:463-530). Count name "QPOSCNT" (:418). The actions are shown as
// action_read gives them once the function is x4 (both edges, :224-230): the
// fake tree cannot recompute them when the function is written.
inline CounterCount ti_eqep(std::uint64_t qposmax = 0xFFFFFFFF) {
  const std::vector<SynapseAction> acts = {kBothEdges, kRisingEdge, kNone};
  return {"QPOSCNT",
          {kX4, kPulseDirection, kIncrease, kDecrease},
          kIncrease,
          true,
          {{0, kBothEdges, acts}, {1, kBothEdges, acts}},
          true,
          qposmax,
          true,
          false,
          false,
          kNormal,
          false};
}

// intel-qep.c: the only function is x4 (:120-122), read-only: no
// function_write in the ops (:146-150); three synapses Phase A, Phase B,
// Index = signal0-2 (:157-173), all "both edges" (:133-144); ceiling (:175-210)
// and enable, off after probe's init (:91-94).
inline CounterCount intel_qep(std::uint64_t qepmax = 0xFFFFFFFF) {
  const std::vector<SynapseAction> acts = {kBothEdges};
  return {"Channel 1 Count",
          {kX4},
          kX4,
          false,
          {{0, kBothEdges, acts}, {1, kBothEdges, acts}, {2, kBothEdges, acts}},
          true,
          qepmax,
          true,
          false,
          false,
          kNormal,
          false};
}

// 104-quad-8.c count Y ("Channel <Y+1> Count", :1180-1188): functions
// :316-321; two synapses, A = signal 2Y and B = signal 2Y+1 (:1118-1128;
// num_synapses 2 leaves the index synapse out, :1175); x4 gives both edges on
// both (:495-497); actions :432-437; count modes :1143-1148; floor always 0
// (:699-704); ceiling 2^24 - 1 (LS7267_CNTR_MAX, :205) in normal mode
// (:853-861).
inline CounterCount quad8(unsigned y, CountMode mode = kNormal) {
  const std::vector<SynapseAction> acts = {kNone, kRisingEdge, kFallingEdge, kBothEdges};
  static const std::string names[] = {"Channel 1 Count", "Channel 2 Count", "Channel 3 Count", "Channel 4 Count",
                                      "Channel 5 Count", "Channel 6 Count", "Channel 7 Count", "Channel 8 Count"};
  return {names[y].c_str(),
          {kPulseDirection, kX1A, kX2A, kX4},
          kX4,
          true,
          {{2 * y, kBothEdges, acts}, {2 * y + 1, kBothEdges, acts}},
          true,
          0xFFFFFF,
          true,
          true,
          true,
          mode,
          true};
}

// Writes counter<dev>/count<y> with the count at `count`.
inline std::string make_counter(const TempTree& t, const CounterCount& c, std::uint64_t count, int dev = 0,
                                unsigned y = 0) {
  const std::string d = "sys/bus/counter/devices/counter" + std::to_string(dev) + "/count" + std::to_string(y) + "/";
  t.write(d + "count", u64_attr(count));
  t.write(d + "name", str_attr(c.name));
  t.write(d + "function", str_attr(kCounterFunctionStr[c.function]));
  t.write(d + "function_available", available_attr(c.functions, kCounterFunctionStr));
  if (!c.function_writable) ::chmod((t.root() / d / "function").c_str(), 0444);
  for (std::size_t i = 0; i < c.synapses.size(); ++i) {
    const CounterSynapse& s = c.synapses[i];
    const std::string a = d + "signal" + std::to_string(s.signal) + "_action";
    t.write(a, str_attr(kSynapseActionStr[s.action]));
    t.write(a + "_available", available_attr(s.actions, kSynapseActionStr));
    t.write(a + "_component_id", std::to_string(i) + "\n");  // "%zu\n" of the synapse index (:711, :924)
  }
  if (c.has_ceiling) t.write(d + "ceiling", u64_attr(c.ceiling));
  if (c.has_enable) t.write(d + "enable", bool_attr(c.enabled));
  if (c.has_count_mode) {
    t.write(d + "count_mode", str_attr(kCountModeStr[c.count_mode]));
    t.write(d + "count_mode_available",
            available_attr(std::vector<CountMode>{kNormal, kRangeLimit, kNonRecycle, kModuloN}, kCountModeStr));
  }
  if (c.has_floor) t.write(d + "floor", u64_attr(0));
  return d;
}

}  // namespace rotahrs::testing::kernel
