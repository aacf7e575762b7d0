#pragma once
// The simulated rig's truth: vehicle motion, table motion and Earth rotation
// combined into what an ideal IMU on the table senses. The table motion is a
// function of time, so the offline simulator (a scheme sequencer) and the
// daemon (whatever its motor thread commanded) share one model. The specific
// force is that of the IMU's own point: the vehicle's translation plus the
// lever arms through which the vehicle's and the table's rotations move it
// (docs/design.md sec. 4.5).
#include <functional>

#include "core/frames.hpp"
#include "motor/scheme.hpp"
#include "sensors/error_model.hpp"
#include "sensors/vehicle_motion.hpp"

namespace rotahrs::sensors {

struct RigSettings {
  double latitude_deg = 30.0;            // deg
  double gravity_m_s2 = 0.0;             // m/s^2; 0 means normal gravity at the latitude
  Mat3 C_b_r = Mat3::Identity();         // true installation DCM
  Vec3 table_offset_d_m = Vec3::Zero();  // table's centre of rotation from the vehicle's reference point, in d
  Vec3 imu_offset_b_m = Vec3::Zero();    // IMU (accelerometers) from the table's centre of rotation, in b
};

using TableMotion = std::function<motor::GimbalState(double t_s)>;
// The table held at zero (AHNR).
TableMotion table_held_at_zero();
TableMotion table_following(const motor::Sequencer& seq);

struct RigState {
  Mat3 C_b_n;         // IMU attitude
  Mat3 C_d_n;         // vehicle attitude
  Vec3 w_ib_b_rad_s;  // inertial body rate
  Vec3 a_imu_n_m_s2;  // acceleration of the IMU point in n
  Vec3 f_b_m_s2;      // specific force: C_n_b (a_imu_n + [0, 0, g])
  motor::GimbalState table;
};

struct IdealImu {
  Vec3 gyro_rad_s;  // mean w_ib_b over the interval
  Vec3 accel_m_s2;  // mean f_b over the interval
};

class SimRig {
 public:
  SimRig(const RigSettings& settings, VehicleMotion vehicle, TableMotion table);
  RigState at(double t_s) const;
  // Interval means by 3-point Gauss-Legendre: exact for rates polynomial to
  // degree 5 within the interval, which the smooth profiles are to ~1e-12.
  IdealImu ideal_imu(double t0_s, double t1_s) const;
  // The same across a kink at kink_s (a table stopped or started at once:
  // its rate steps there, and the rule, off by up to 0.22 of the sample's
  // turn across such a step, holds on each side): the two sides are
  // integrated apart. A kink outside (t0_s, t1_s) changes nothing.
  IdealImu ideal_imu(double t0_s, double t1_s, double kink_s) const;
  // What the encoders report at t: the angles at t - delay, quantised.
  TableAngles encoder_angles(double t_s, const EncoderSettings& encoder) const {
    return quantise_table(at(t_s - encoder.delay_s).table.angles, encoder.resolution_deg);
  }
  double gravity_m_s2() const { return g_m_s2_; }

 private:
  RigSettings settings_;
  VehicleMotion vehicle_;
  TableMotion table_;
  Vec3 w_ie_n_rad_s_;
  double g_m_s2_;
  Vec3 imu_offset_r_m_;  // the IMU offset in platform axes
  bool lever_arm_ = false;
};

}  // namespace rotahrs::sensors
