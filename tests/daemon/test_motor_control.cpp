// The motor thread's logic (daemon/motor_control.hpp) on a perfect table, tick
// by tick: a park or stop requested mid-turn never asks the table to stop
// dead. Truth: the commanded angles differentiated numerically, against the
// closed-form peak acceleration of the raised-cosine profile.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "daemon/motor_control.hpp"

namespace rotahrs::daemon {
namespace {

constexpr std::int64_t kTickNs = 5'000'000;  // 200 Hz
constexpr double kTick_s = 5e-3;

// Goes exactly where it is told: encoders = command. With encoder_late_ns,
// its encoders are that late: a reading stamped t holds the angles
// commanded at t - encoder_late_ns (the delay motor's encoder_delay_s is for).
class PerfectTable final : public TableDriver {
 public:
  explicit PerfectTable(std::int64_t encoder_late_ns = 0) : late_ns_(encoder_late_ns) {}
  void command(const motor::GimbalState& cmd, std::int64_t t_ns) override {
    t_ns_ = t_ns;
    commanded.push_back(cmd.angles);
    times_ns_.push_back(t_ns);
  }
  bool read_encoders(EncoderSample& out) override {
    if (commanded.empty()) {
      out = {t_ns_, TableAngles{}};
      return true;
    }
    // The newest command at or before t - late (the first one before that).
    std::size_t k = times_ns_.size() - 1;
    while (k > 0 && times_ns_[k] > t_ns_ - late_ns_) --k;
    out = {t_ns_, commanded[k]};
    return true;
  }
  std::vector<TableAngles> commanded;  // one per tick

 private:
  std::int64_t late_ns_;
  std::vector<std::int64_t> times_ns_;
  std::int64_t t_ns_ = 0;
};

struct Rig {
  MotorSettings settings;
  motor::Sequencer seq{motor::RotaryScheme::paper16(2.0)};
  PerfectTable table;
  Ring<EncoderSample> encoders{64};
  Ring<Event> events{1024};
  MotorController motor;
  std::int64_t t_ns = 0;

  static MotorSettings two_second_steps() {
    MotorSettings s;
    s.step_duration_s = 2.0;
    s.home_rate_deg_s = 90.0;
    return s;
  }
  // encoder_delay_s: what the controller is told; encoder_late_s: what the table does.
  explicit Rig(double encoder_delay_s = 0.0, double encoder_late_s = 0.0)
      : settings(two_second_steps()),
        table(std::llround(encoder_late_s * 1e9)),
        motor(settings, encoder_delay_s, seq, table, encoders, events, 0) {}

  void run_until(double t_s) {
    for (; static_cast<double>(t_ns) * 1e-9 < t_s; t_ns += kTickNs) {
      motor.tick(t_ns);
      for (EncoderSample e; encoders.pop(e);) {
      }
    }
  }
  // Largest |second difference| of the commanded angles, rad/s^2.
  double peak_acceleration() const {
    double peak = 0.0;
    const auto& c = table.commanded;
    for (std::size_t i = 1; i + 1 < c.size(); ++i) {
      const double az = c[i + 1].outer_z_rad - 2 * c[i].outer_z_rad + c[i - 1].outer_z_rad;
      const double ay = c[i + 1].inner_y_rad - 2 * c[i].inner_y_rad + c[i - 1].inner_y_rad;
      peak = std::max(peak, std::max(std::abs(az), std::abs(ay)) / (kTick_s * kTick_s));
    }
    return peak;
  }
};

// theta(t) = pi (t/T - sin(2 pi t/T) / (2 pi)) for a 180 deg turn of T seconds: peak 2 pi^2 / T^2.
double raised_cosine_peak_acceleration(double angle_rad, double duration_s) {
  return angle_rad * 2.0 * M_PI / (duration_s * duration_s);
}

TEST(MotorControl, ParkRequestedMidTurnWaitsForTheTurnToEndThenHomesSmoothly) {
  enum class Request { kParkCommand, kStop, kParkCommandThenStop };
  for (const Request request : {Request::kParkCommand, Request::kStop, Request::kParkCommandThenStop}) {
    const int stop = static_cast<int>(request);
    Rig rig;
    rig.motor.request_run();
    rig.run_until(2.7);  // 0.7 s into the second 2 s turn (inner y +, ends at az 180, ay 180)
    ASSERT_TRUE(rig.motor.rotation_active());
    if (request == Request::kStop)
      rig.motor.request_park();
    else
      rig.motor.request_hold(true);
    if (request == Request::kParkCommandThenStop) {
      rig.run_until(3.2);  // the stop comes while the park still waits for the turn to end
      rig.motor.request_park();
    }
    rig.run_until(12.0);
    EXPECT_TRUE(rig.motor.parked()) << "stop " << stop;
    const TableAngles end = rig.table.commanded.back();
    EXPECT_NEAR(end.outer_z_rad, 0.0, 1e-12);
    EXPECT_NEAR(end.inner_y_rad, 0.0, 1e-12);

    // The turn completed: (180, 180) deg was reached before homing began.
    const bool reached = std::any_of(rig.table.commanded.begin(), rig.table.commanded.end(), [](const TableAngles& a) {
      return std::abs(a.outer_z_rad - M_PI) < 1e-6 && std::abs(a.inner_y_rad - M_PI) < 1e-6;
    });
    EXPECT_TRUE(reached) << "stop " << stop;
    // No step in rate: the acceleration stays that of the scheme's turns
    // (the homing move, 180 deg in 4 s, is gentler). Stopping dead at 0.35 of
    // a turn would show ~2.5 rad/s lost in one 5 ms tick: 500 rad/s^2.
    const double limit = raised_cosine_peak_acceleration(M_PI, 2.0);
    std::printf("request %d: peak commanded acceleration %.3f rad/s^2 (raised-cosine peak %.3f)\n", stop,
                rig.peak_acceleration(), limit);
    EXPECT_LT(rig.peak_acceleration(), 1.05 * limit) << "stop " << stop;
    EXPECT_GT(rig.peak_acceleration(), 0.8 * limit) << "the turns themselves were seen";
  }
}

TEST(MotorControl, ParkJustAfterATurnEndsWaitsForTheNextTurnThenResumeRestartsTheScheme) {
  // Turns run back to back: 10 ms into the third turn (scheme start 0.001 s,
  // turns of 2 s), the park waits for that turn to end at 6.001 s at
  // (0, 180) deg, then homes 180 deg at a 90 deg/s peak: 2 pi / (pi / 2) = 4 s.
  Rig rig;
  rig.motor.request_run();
  rig.run_until(4.011);
  rig.motor.request_hold(true);
  rig.run_until(6.0);
  EXPECT_FALSE(rig.motor.rotation_active()) << "parking, the turn finishing";
  EXPECT_GT(rig.table.commanded.back().inner_y_rad, 0.9 * M_PI) << "still turning towards 180 deg";
  rig.run_until(9.95);
  EXPECT_FALSE(rig.motor.parked()) << "homing ends at 10.001 s";
  rig.run_until(10.1);
  EXPECT_TRUE(rig.motor.parked());
  rig.motor.request_hold(false);
  rig.run_until(10.5);
  EXPECT_TRUE(rig.motor.rotation_active()) << "resume: the scheme from home";
  EXPECT_LT(rig.peak_acceleration(), 1.05 * raised_cosine_peak_acceleration(M_PI, 2.0));
}

// Stall detection compares each encoder reading with the plan at the time the
// reading was true: its stamp minus motor's encoder delay. Encoders 50 ms
// late on 180 deg turns of 2 s (peak rate 180 deg/s) lag the plan by up to
// 9 deg at their own stamps, beyond the 2 deg stall threshold for far longer
// than its 0.2 s: with the delay configured, a whole cycle runs without a
// stall; told no delay, the same table is taken for stalling.
TEST(MotorControl, LateEncodersAreNoStallWhenTheirDelayIsConfigured) {
  constexpr double kLate_s = 0.05;
  Rig configured(kLate_s, kLate_s), unconfigured(0.0, kLate_s);
  for (Rig* rig : {&configured, &unconfigured}) {
    rig->motor.request_run();
    rig->run_until(rig->seq.cycle_s() + 1.0);
  }
  EXPECT_EQ(configured.motor.stalls(), 0u);
  EXPECT_FALSE(configured.motor.stalled());
  EXPECT_TRUE(configured.motor.rotation_active());
  EXPECT_GT(unconfigured.motor.stalls(), 0u) << "the lag itself is beyond the threshold: the test can see a stall";
}

}  // namespace
}  // namespace rotahrs::daemon
