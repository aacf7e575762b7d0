#pragma once
// Housekeeping -> estimator thread: what a command or a calibration changes
// in the navigator. Fixed size, through a Ring; applied between passes with
// record::apply_nav_request, and recorded there as it is (the estimator
// stamps t_ns), so that a replay applies it at the same place.
#include "record/log_format.hpp"

namespace rotahrs::daemon {

using EstimatorRequest = record::NavRequestRecord;

}  // namespace rotahrs::daemon
