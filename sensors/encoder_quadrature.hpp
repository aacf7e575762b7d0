#pragma once
// x4 quadrature decoding from edge events (libgpiod line events) or sampled
// levels, for encoders slow enough for software decoding (a few kHz).
//
// Bounces decode correctly by themselves: a bounce is an edge and its
// reverse, +1 then -1. What breaks the count is a lost edge; it is detected
// when a line reports an edge to the level it already has (edge events) or
// when both lines change at once (sampled levels). After a detection the
// count may be off by a few counts: the caller should mark the angle
// suspect and re-reference.
#include <cstdint>

#include "core/samples.hpp"

namespace rotahrs::sensors {

using rotahrs::EdgeEvent;
using rotahrs::QuadLine;

struct QuadratureSettings {
  // Two edges on one line closer than this, the second undoing the first,
  // count as a bounce (diagnostic only; the count stays exact).
  std::int64_t bounce_ns = 20'000;
};

struct QuadratureStats {
  std::uint64_t edges = 0;
  std::uint64_t dropped_edges = 0;           // edge to the level the line already had
  std::uint64_t impossible_transitions = 0;  // both lines changed between two samples
  std::uint64_t bounces = 0;
};

class QuadratureDecoder {
 public:
  // Levels of A and B when decoding starts (read from the lines).
  QuadratureDecoder(bool a_level, bool b_level, QuadratureSettings settings = {});

  // Real-time safe: a table look-up per event.
  void on_edge(const EdgeEvent& e);
  void on_levels(std::int64_t t_ns, bool a_level, bool b_level);

  // Positive when A leads B.
  std::int64_t count() const { return count_; }
  const QuadratureStats& stats() const { return stats_; }
  bool count_suspect() const { return stats_.dropped_edges + stats_.impossible_transitions > 0; }

 private:
  // Applies the transition to new_state; false if both bits changed.
  bool step_to(unsigned new_state);

  QuadratureSettings settings_;
  unsigned state_ = 0;  // (A << 1) | B
  std::int64_t count_ = 0;
  QuadratureStats stats_;
  std::int64_t last_edge_t_ns_[2] = {INT64_MIN, INT64_MIN};
  bool last_edge_rising_[2] = {false, false};
};

}  // namespace rotahrs::sensors
