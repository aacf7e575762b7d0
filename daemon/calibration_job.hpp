#pragma once
// The installation calibration on the live table (command "calibrate",
// docs/daemon.md "Calibrate"), in its two halves:
//  - estimator thread: DwellCollector averages each dwell window of the
//    accepted IMU samples (no allocation) and hands the four dwells over;
//  - housekeeping: CalibrationJob starts the procedure on the motor, solves
//    calibrate_installation once the dwells are in, saves the file and sends
//    the new C_b_r to the navigator; or fails, saying why.
#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "daemon/estimator_requests.hpp"
#include "daemon/motor_control.hpp"
#include "daemon/rings.hpp"
#include "estimator/calibration.hpp"
#include "motor/moves.hpp"

namespace rotahrs::daemon {

// Estimator thread -> housekeeping: the procedure and, once done, its dwells.
struct CalibrationHandoff {
  explicit CalibrationHandoff(const CalibrationSettings& settings);
  const motor::CalibrationPlan plan;         // immutable once built: read by the estimator thread
  std::array<CalibrationDwell, 4> dwells{};  // written by the estimator, then ready (release)
  std::atomic<bool> ready{false};
};

// The estimator thread's side: averages each dwell of the procedure that
// started at `start_s` (daemon time). No allocation.
class DwellCollector {
 public:
  // A new procedure (or none: start_s < 0) starts the averages over.
  void follow(double start_s);
  // One accepted sample covering [t_s - dt_s, t_s] (daemon time), the table
  // at `table`. After the last window the dwells go to `out` (once per procedure).
  void add(const ImuSample& s, double t_s, double dt_s, const TableAngles& table, CalibrationHandoff& out);

 private:
  double start_s_ = -1.0;
  std::array<DwellAverager, 4> avg_{};
  bool delivered_ = false;
};

// The housekeeping side.
class CalibrationJob {
 public:
  CalibrationJob(const DaemonConfig& cfg, std::string calibration_path, MotorController& motor,
                 CalibrationHandoff& handoff, Ring<EstimatorRequest>& estimator_requests);
  // The calibrate command: the table goes to the procedure (CommandJob refuses it while parked).
  void start(DaemonStatus& st);
  // Each period: progress, the result once the dwells are in, or the failure.
  void update(DaemonStatus& st, std::int64_t now_ns);
  // The procedure runs or its result is pending (the lifecycle's "calibrating").
  bool active() const { return active_; }

 private:
  void fail(DaemonStatus& st, const std::string& why);
  void finish(DaemonStatus& st);

  const DaemonConfig& cfg_;
  std::string path_;
  MotorController& motor_;
  CalibrationHandoff& handoff_;
  Ring<EstimatorRequest>& requests_;
  bool active_ = false;
  std::int64_t left_ns_ = -1;  // when the motor left the procedure, -1 while in it
};

}  // namespace rotahrs::daemon
