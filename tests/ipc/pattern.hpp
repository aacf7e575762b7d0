#pragma once
// Test pattern for torn-read checks: snapshot number i has t_ns = i and every
// other word a hash of (i, word index), so a copy mixing two writes fails
// check_pattern. Doubles are kept in [1, 2) so no NaN ever travels.
#include <array>
#include <bit>
#include <cstdint>

#include "ipc/snapshot.hpp"

namespace rotahrs::ipc::test {

using Words = std::array<std::uint64_t, ROTAHRS_SNAPSHOT_WORDS>;

inline std::uint64_t pattern_word(std::uint64_t i, std::uint64_t k) {
  std::uint64_t z = i * 0x9E3779B97F4A7C15ULL + k * 0xBF58476D1CE4E5B9ULL + 0x94D049BB133111EBULL;  // splitmix64
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return (z & 0x000FFFFFFFFFFFFFULL) | 0x3FF0000000000000ULL;
}

inline Snapshot make_pattern(std::uint64_t i) {
  Words w{};
  w[0] = i;
  for (std::uint64_t k = 1; k < w.size(); ++k) w[k] = pattern_word(i, k);
  return std::bit_cast<Snapshot>(w);
}

inline bool check_pattern(const Snapshot& s) {
  const auto w = std::bit_cast<Words>(s);
  for (std::uint64_t k = 1; k < w.size(); ++k) {
    if (w[k] != pattern_word(w[0], k)) return false;
  }
  return true;
}

}  // namespace rotahrs::ipc::test
