#include "sensors/encoder_quadrature.hpp"

namespace rotahrs::sensors {
namespace {

// Forward (A leads B) is 00 -> 10 -> 11 -> 01 -> 00 with state (A << 1) | B.
// kDelta[old][new]: +1 forward, -1 backward, 0 unchanged, 2 impossible.
constexpr int kImpossible = 2;
constexpr int kDelta[4][4] = {
    {0, -1, +1, kImpossible},
    {+1, 0, kImpossible, -1},
    {-1, kImpossible, 0, +1},
    {kImpossible, +1, -1, 0},
};

}  // namespace

QuadratureDecoder::QuadratureDecoder(bool a_level, bool b_level, QuadratureSettings settings)
    : settings_(settings), state_((a_level ? 2u : 0u) | (b_level ? 1u : 0u)) {}

bool QuadratureDecoder::step_to(unsigned new_state) {
  const int d = kDelta[state_][new_state];
  if (d == kImpossible) {
    ++stats_.impossible_transitions;
    state_ = new_state;  // direction unknown: follow the lines, count nothing
    return false;
  }
  count_ += d;
  state_ = new_state;
  return true;
}

void QuadratureDecoder::on_edge(const EdgeEvent& e) {
  ++stats_.edges;
  const unsigned line = e.line == QuadLine::kA ? 0u : 1u;
  const unsigned bit = line == 0 ? 2u : 1u;
  const bool level = (state_ & bit) != 0;
  const std::int64_t last = last_edge_t_ns_[line];
  // Unsigned difference: kernel timestamps are trusted for order, not range.
  if (last != INT64_MIN && e.t_ns >= last && e.rising != last_edge_rising_[line] &&
      static_cast<std::uint64_t>(e.t_ns) - static_cast<std::uint64_t>(last) <
          static_cast<std::uint64_t>(settings_.bounce_ns)) {
    ++stats_.bounces;
  }
  last_edge_t_ns_[line] = e.t_ns;
  last_edge_rising_[line] = e.rising;
  if (level == e.rising) {
    // The opposite edge was lost. If the other line did not move meanwhile,
    // the lost edge and this one cancel and the count is still right.
    ++stats_.dropped_edges;
    return;
  }
  step_to(e.rising ? (state_ | bit) : (state_ & ~bit));
}

void QuadratureDecoder::on_levels(std::int64_t /*t_ns*/, bool a_level, bool b_level) {
  step_to((a_level ? 2u : 0u) | (b_level ? 1u : 0u));
}

}  // namespace rotahrs::sensors
