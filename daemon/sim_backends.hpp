#pragma once
// The simulated rig behind the backend interfaces: a table that follows the
// motor thread's plan and an IMU that senses that same plan through SimRig,
// with the configured sensor errors and injected faults. The shared truth is
// a seqlocked PlanPair: the IMU thread never blocks on the motor thread.
#include <atomic>
#include <cstdint>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"
#include "daemon/rt.hpp"
#include "daemon/table_plan.hpp"
#include "sensors/error_model.hpp"
#include "sensors/sim_rig.hpp"

namespace rotahrs::daemon {

// The simulated rig from the [sim] keys: the static vehicle, the rig (latitude,
// true installation) and the IMU's errors, as SimWorld and SimImu use them and
// an offline harness of the same rig must (tests/daemon/test_fault_matrix.cpp).
sensors::VehicleMotion sim_vehicle(const SimSettings& s);
sensors::RigSettings sim_rig_settings(const SimSettings& s);
sensors::TriadErrorSettings sim_gyro_errors(const SimSettings& s);
sensors::TriadErrorSettings sim_accel_errors(const SimSettings& s);

// Truth shared by the simulated table and IMU. t0_ns is daemon time zero.
class SimWorld : public TruthSource {
 public:
  SimWorld(const DaemonConfig& cfg, const motor::Sequencer& seq, std::int64_t t0_ns);
  double t_s(std::int64_t t_ns) const { return static_cast<double>(t_ns - t0_ns_) * 1e-9; }
  std::int64_t t0_ns() const { return t0_ns_; }
  const sensors::SimRig& rig() const { return rig_; }
  motor::GimbalState table_at(double t_s) const { return plan_.load().at(seq_, t_s); }
  SharedPlan& plan() { return plan_; }
  const SharedPlan& plan() const { return plan_; }
  const motor::Sequencer& sequencer() const { return seq_; }
  Attitude vehicle_attitude(std::int64_t t_ns) const override;

 private:
  const motor::Sequencer& seq_;
  std::int64_t t0_ns_;
  SharedPlan plan_;
  sensors::SimRig rig_;
};

class SimImu : public ImuSource {
 public:
  SimImu(const DaemonConfig& cfg, const SimWorld& world);
  Result wait_sample(ImuSample& out) override;
  LoopStats& loop_stats() override { return stats_; }

 private:
  const SimWorld& world_;
  FaultSettings faults_;
  double gyro_range_rad_s_, accel_range_m_s2_;
  LoopStats stats_;
  PeriodicLoop loop_;
  sensors::TriadErrorModel gyro_, accel_;
  int bad_left_;
  int bad_kind_ = 0;
};

class SimTable : public TableDriver {
 public:
  SimTable(const DaemonConfig& cfg, SimWorld& world);
  void command(const motor::GimbalState& cmd, std::int64_t t_ns) override;
  bool read_encoders(EncoderSample& out) override;
  void plan_changed(const PlanPair& plan) override;

 private:
  SimWorld& world_;
  FaultSettings faults_;
  double resolution_deg_, delay_s_;
  bool stalled_ = false;  // injected stall in force: the table ignores commands
};

}  // namespace rotahrs::daemon
