#include "daemon/calibration_job.hpp"

#include <algorithm>
#include <utility>

#include <spdlog/spdlog.h>

#include "storage/calibration_file.hpp"

namespace rotahrs::daemon {
namespace {

motor::CalibrationPlan calibration_plan(const CalibrationSettings& c) {
  const auto dirs = calibration_directions();
  return motor::make_calibration_plan({dirs.begin(), dirs.end()}, c.settle_s, c.dwell_s, c.peak_rate_deg_s * kDegToRad);
}

}  // namespace

CalibrationHandoff::CalibrationHandoff(const CalibrationSettings& settings) : plan(calibration_plan(settings)) {}

void DwellCollector::follow(double start_s) {
  if (start_s == start_s_) return;
  start_s_ = start_s;
  avg_ = {};
  delivered_ = false;
}

void DwellCollector::add(const ImuSample& s, double t_s, double dt_s, const TableAngles& table,
                         CalibrationHandoff& out) {
  if (start_s_ < 0.0 || delivered_) return;
  const std::vector<motor::DwellWindow>& windows = out.plan.windows;
  const double t_plan_s = t_s - start_s_;
  for (std::size_t i = 0; i < avg_.size() && i < windows.size(); ++i)
    if (const double mid_s = t_plan_s - 0.5 * dt_s; mid_s >= windows[i].start_s && mid_s < windows[i].end_s)
      avg_[i].add(s.accel_m_s2, s.gyro_rad_s, table, dt_s);
  delivered_ = t_plan_s > windows.back().end_s;
  if (!delivered_) return;
  for (std::size_t i = 0; i < out.dwells.size(); ++i) out.dwells[i] = avg_[i].finish(windows[i].commanded);
  out.ready.store(true, std::memory_order_release);
}

CalibrationJob::CalibrationJob(const DaemonConfig& cfg, std::string calibration_path, MotorController& motor,
                               CalibrationHandoff& handoff, Ring<EstimatorRequest>& estimator_requests)
    : cfg_(cfg), path_(std::move(calibration_path)), motor_(motor), handoff_(handoff), requests_(estimator_requests) {}

void CalibrationJob::start(DaemonStatus& st) {
  active_ = true;
  left_ns_ = -1;
  st.calibration = CalibrationState::kRunning;
  st.calibration_progress = 0.0;
  handoff_.ready.store(false, std::memory_order_relaxed);
  motor_.request_calibration();  // before releasing a park: the table goes straight to the procedure
  motor_.request_hold(false);
  spdlog::info("command: calibrate (installation, {:.1f} s on the table)", handoff_.plan.plan.duration_s());
}

void CalibrationJob::fail(DaemonStatus& st, const std::string& why) {
  st.calibration = CalibrationState::kFailed;
  st.detail = "calibration failed: " + why;
  active_ = false;
  spdlog::error("{}", st.detail);
}

void CalibrationJob::update(DaemonStatus& st, std::int64_t now_ns) {
  if (!active_) return;
  st.calibration_progress = motor_.calibration_progress();
  if (handoff_.ready.exchange(false, std::memory_order_acquire)) {
    finish(st);
    return;
  }
  // Out of the procedure before its last dwell: a stall, a park or a stop took the table.
  constexpr std::int64_t kGraceNs = 1'000'000'000;  // the motor takes the request within a tick
  if (motor_.calibrating()) {
    left_ns_ = -1;
  } else if (left_ns_ < 0) {
    left_ns_ = now_ns;
  } else if (now_ns - left_ns_ > kGraceNs) {
    fail(st, "the table left the procedure before the last dwell (stall, park or stop)");
  }
}

void CalibrationJob::finish(DaemonStatus& st) {
  active_ = false;
  storage::CalibrationRecord rec;
  try {
    // The vehicle level and still (f_d = +z, the default); a dwell may come
    // out a sample short of calibration.dwell_s at the window edges.
    InstallCalibrationSettings settings;
    settings.min_dwell_s = std::min(settings.min_dwell_s, cfg_.calibration.dwell_s - 2.0 / cfg_.imu.rate_hz);
    rec.result = calibrate_installation(handoff_.dwells, settings);
  } catch (const CalibrationError& e) {
    fail(st, std::string("refused: ") + e.what());
    return;
  }
  rec.created_utc = storage::utc_now_iso8601();
  rec.imu_id = to_string(cfg_.imu.backend);
  rec.table_id = to_string(cfg_.motor.backend);
  try {
    storage::save_calibration(path_, rec);
  } catch (const std::exception& e) {
    fail(st, "not saved (" + path_ + "): " + e.what());
    return;
  }
  EstimatorRequest r;
  r.kind = EstimatorRequest::Kind::kSetInstallation;
  r.C_b_r = record::to_row_major(rec.result.C_b_r);
  if (!requests_.push(r)) {
    fail(st, "saved but not applied: estimator request ring full");
    return;
  }
  st.calibration = CalibrationState::kDone;
  st.calibration_progress = 1.0;
  st.detail.clear();
  spdlog::info("calibration done: {}; saved to {}", rec.result.verdict, path_);
}

}  // namespace rotahrs::daemon
