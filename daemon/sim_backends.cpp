#include "daemon/sim_backends.hpp"

#include <cmath>
#include <limits>

namespace rotahrs::daemon {
namespace {

constexpr double kSwitchLead_s = 0.001;  // plan switches take effect this far in the future

bool in_window(double t, double at, double length) { return at >= 0.0 && t >= at && t < at + length; }

}  // namespace

sensors::VehicleMotion sim_vehicle(const SimSettings& s) {
  sensors::VehicleMotionSettings m;
  m.initial = {s.pitch_deg, s.roll_deg, s.heading_deg};
  return sensors::VehicleMotion(m);
}

sensors::RigSettings sim_rig_settings(const SimSettings& s) {
  return {
      s.latitude_deg, 0.0,
      dcm_from_euler({s.install_pitch_deg * kDegToRad, s.install_roll_deg * kDegToRad, s.install_yaw_deg * kDegToRad})};
}

sensors::TriadErrorSettings sim_gyro_errors(const SimSettings& s) {
  sensors::TriadErrorSettings e;
  e.bias = Vec3::Constant(s.gyro_bias_deg_h * kDegPerHourToRadPerSec);
  const double m = s.gyro_misalignment_deg * kDegToRad;
  // The sign pattern of docs/design.md sec. 6.2 (xy, xz, yx, yz, zx, zy) = (-, -, -, -, -, +).
  e.dK << s.gyro_scale_factor_ppm * 1e-6, -m, -m, -m, s.gyro_scale_factor_ppm * 1e-6, -m, -m, m,
      s.gyro_scale_factor_ppm * 1e-6;
  e.noise_density = s.gyro_noise_deg_s_rthz * kDegToRad;
  return e;
}

sensors::TriadErrorSettings sim_accel_errors(const SimSettings& s) {
  sensors::TriadErrorSettings e;
  e.bias = Vec3::Constant(s.accel_bias_mg * 1e-3 * 9.80665);
  e.noise_density = s.accel_noise_ug_rthz * 1e-6 * 9.80665;
  return e;
}

SimWorld::SimWorld(const DaemonConfig& cfg, const motor::Sequencer& seq, std::int64_t t0_ns)
    : seq_(seq),
      t0_ns_(t0_ns),
      rig_(sim_rig_settings(cfg.sim), sim_vehicle(cfg.sim), [this](double t) { return table_at(t); }) {}

Attitude SimWorld::vehicle_attitude(std::int64_t t_ns) const { return attitude_from_dcm(rig_.at(t_s(t_ns)).C_d_n); }

SimImu::SimImu(const DaemonConfig& cfg, const SimWorld& world)
    : world_(world),
      faults_(cfg.fault),
      gyro_range_rad_s_(cfg.imu.gyro_range_deg_s * kDegToRad),
      accel_range_m_s2_(cfg.imu.accel_range_g * 9.80665),
      loop_(world.t0_ns(), std::llround(1e9 / (cfg.imu.rate_hz * (1.0 + cfg.sim.imu_clock_ppm * 1e-6))), stats_,
            /*catch_up=*/true),
      gyro_(sim_gyro_errors(cfg.sim), sensors::derive_seed(cfg.sim.seed, 1)),
      accel_(sim_accel_errors(cfg.sim), sensors::derive_seed(cfg.sim.seed, 2)),
      bad_left_(cfg.fault.bad_samples_count) {}

ImuSource::Result SimImu::wait_sample(ImuSample& out) {
  // The sample covers the period that ended at this deadline: it is
  // stamped there, as a data-ready timestamp would be.
  const std::int64_t t_ns = loop_.wait();
  const double t1 = world_.t_s(t_ns), t0 = t1 - static_cast<double>(loop_.period_ns()) * 1e-9;
  const double dt = t1 - t0;
  // A plan switch may stop the table at once (an injected stall).
  const sensors::IdealImu ideal = world_.rig().ideal_imu(t0, t1, world_.plan().load().switch_s);
  out.t_ns = t_ns;
  out.gyro_rad_s = gyro_.apply(ideal.gyro_rad_s, dt);
  out.accel_m_s2 = accel_.apply(ideal.accel_m_s2, dt);

  if (in_window(t1, faults_.imu_gap_at_s, faults_.imu_gap_for_s)) return Result::kNone;
  if (faults_.clock_jump_at_s >= 0.0 && t1 >= faults_.clock_jump_at_s)
    out.t_ns += std::llround(faults_.clock_jump_s * 1e9);
  if (faults_.bad_samples_at_s >= 0.0 && t1 >= faults_.bad_samples_at_s && bad_left_ > 0) {
    --bad_left_;
    switch (bad_kind_++ % 3) {
      case 0:
        out.gyro_rad_s.x() = std::numeric_limits<double>::quiet_NaN();
        break;
      case 1:
        out.accel_m_s2.z() = 2.0 * accel_range_m_s2_;
        break;  // beyond full scale: corrupt
      default:
        out.gyro_rad_s.y() = gyro_range_rad_s_;
        break;  // pinned at full scale
    }
  }
  return Result::kSample;
}

SimTable::SimTable(const DaemonConfig& cfg, SimWorld& world)
    : world_(world),
      faults_(cfg.fault),
      resolution_deg_(cfg.motor.encoder_resolution_deg),
      delay_s_(cfg.sim.encoder_delay_s) {}

void SimTable::command(const motor::GimbalState&, std::int64_t t_ns) {
  // The simulated table is position-controlled: it is where the plan says,
  // unless a stall is injected, when it stops where it is.
  const double t = world_.t_s(t_ns);
  const bool stall_now = in_window(t, faults_.stall_at_s, faults_.stall_for_s);
  if (stall_now && !stalled_) {
    const PlanPair truth = world_.plan().load();
    const double switch_s = t + kSwitchLead_s;
    const TableAngles here = truth.at(world_.sequencer(), switch_s).angles;
    world_.plan().store(truth.then(TablePlan{TablePlan::Kind::kHold, switch_s, here, here, 0.0}, switch_s));
  }
  stalled_ = stall_now;
}

bool SimTable::read_encoders(EncoderSample& out) {
  out.t_ns = monotonic_ns();
  const TableAngles a = world_.table_at(world_.t_s(out.t_ns) - delay_s_).angles;
  out.angles = sensors::quantise_table(a, resolution_deg_);
  return true;
}

void SimTable::plan_changed(const PlanPair& plan) {
  if (stalled_) return;
  const PlanPair current = world_.plan().load();
  PlanPair truth = current.then(plan.after, plan.switch_s);
  // A move starts from where the table really is (after a stall, not where it was told to be).
  if (truth.after.kind == TablePlan::Kind::kMove)
    truth.after.from = current.at(world_.sequencer(), plan.switch_s).angles;
  world_.plan().store(truth);
}

}  // namespace rotahrs::daemon
