#include "daemon/command_job.hpp"

#include <spdlog/spdlog.h>

namespace rotahrs::daemon {

void CommandJob::apply(DaemonStatus& st) {
  for (const DaemonCommand& c : queue_.take(st)) {
    switch (c.kind) {
      case DaemonCommand::Kind::kSetHeading: {
        EstimatorRequest r;
        r.heading_deg = c.heading_deg;
        if (!requests_.push(r)) spdlog::error("set-heading lost: estimator request ring full");
        st.flags.heading_set = true;
        spdlog::info("command: set-heading {:.3f} deg", c.heading_deg);
        break;
      }
      case DaemonCommand::Kind::kGyrocompass: {
        EstimatorRequest r;
        r.kind = EstimatorRequest::Kind::kGyrocompass;
        if (!requests_.push(r)) spdlog::error("gyrocompass lost: estimator request ring full");
        spdlog::info("command: gyrocompass (aligning again at rest, the heading from the Earth rate)");
        break;
      }
      case DaemonCommand::Kind::kPark:
        park_commanded_ = true;
        motor_.request_hold(true);
        spdlog::info("command: park (table home and hold, estimator without rotation)");
        break;
      case DaemonCommand::Kind::kResume:
        park_commanded_ = false;
        motor_.request_hold(false);
        spdlog::info("command: resume (rotary scheme from home)");
        break;
      case DaemonCommand::Kind::kCalibrate:
        if (park_commanded_) {  // parking or parked: the table stays parked until resume
          st.detail = "calibrate refused: the table is parked until resume; send resume first";
          spdlog::warn("command: {}", st.detail);
          break;
        }
        calibration_.start(st);
        break;
    }
  }
}

}  // namespace rotahrs::daemon
