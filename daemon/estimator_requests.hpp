#pragma once
// Housekeeping -> estimator thread: what a command or a calibration changes
// in the navigator. Fixed size, through a Ring; applied between passes with
// record::apply_nav_request, and recorded there as it is (the estimator
// stamps t_ns), so that a replay applies it at the same place.
#include <array>
#include <cstddef>
#include <cstdint>

#include "core/frames.hpp"
#include "record/log_format.hpp"

namespace rotahrs::daemon {

using EstimatorRequest = record::NavRequestRecord;

inline std::array<double, 9> to_row_major(const Mat3& m) {
  std::array<double, 9> a{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[static_cast<std::size_t>(3 * i + j)] = m(i, j);
  return a;
}

inline Mat3 from_row_major(const std::array<double, 9>& a) {
  Mat3 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = a[static_cast<std::size_t>(3 * i + j)];
  return m;
}

}  // namespace rotahrs::daemon
