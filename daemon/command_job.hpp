#pragma once
// Housekeeping: applies the validated commands of the CommandQueue in the
// period they arrive: set-heading to the navigator (estimator request ring),
// park and resume to the motor thread, calibrate to the CalibrationJob.
#include "daemon/backends.hpp"
#include "daemon/calibration_job.hpp"
#include "daemon/command_queue.hpp"
#include "daemon/estimator_requests.hpp"
#include "daemon/motor_control.hpp"
#include "daemon/rings.hpp"

namespace rotahrs::daemon {

class CommandJob {
 public:
  CommandJob(CommandQueue& queue, MotorController& motor, Ring<EstimatorRequest>& estimator_requests,
             CalibrationJob& calibration)
      : queue_(queue), motor_(motor), requests_(estimator_requests), calibration_(calibration) {}

  // Applies what was posted since the last period; flags, counters and detail into st.
  void apply(DaemonStatus& st);
  // A park command holds the table until resume (calibrate is refused meanwhile): the lifecycle's input.
  bool park_commanded() const { return park_commanded_; }

 private:
  CommandQueue& queue_;
  MotorController& motor_;
  Ring<EstimatorRequest>& requests_;
  CalibrationJob& calibration_;
  bool park_commanded_ = false;
};

}  // namespace rotahrs::daemon
