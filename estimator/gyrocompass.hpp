#pragma once
// Gyrocompassing with the rotating table (issue 13, docs/estimator.md sec. 8):
// north from the Earth rate, the vehicle at rest and the table turning.
//
// Each IMU interval gives the vehicle's inertial rotation in d exactly from
// the gyro increment and the encoder angles at the interval's ends,
//   exp([y dt]) = C_b_d(start) exp([g dt]) C_b_d(end)^T,   C_b_d = C_r_d C_b_r,
// so y = w_ie_d + C_b_d(mid) b + e: the Earth rate, constant in d while the
// vehicle rests, plus the gyro bias b (constant in b, turned by the table)
// and white noise e. A weighted least-squares fit of the six unknowns
// [w_ie_d, b] separates them (the table makes the bias regressor vary). The
// noise comes from the data: from the scatter of the per-cycle Earth rates
// (cycles run home to home, where the encoders' quantisation is zero; per
// sample it would dominate), or, with fewer than two whole cycles, from the
// per-sample residuals (larger: conservative). The horizontal part of
// w_ie_d, levelled with gravity, points north.
//
// That telescoping of the angle errors is what the fit rests on: an angle
// off by delta at one interval's end is off by the same at the next one's
// start, and the two cancel in the sums. Intervals whose end angle is
// inexact (interpolated across a hole in the encoder samples) are therefore
// chained with the gyro into one interval, closed at the next exact angle,
// never left out; only where the gyro itself breaks off (a gap, unknown
// table angles) does a chain end, and the two angles at the break, which no
// longer cancel, enter the 1-sigma at their error bounds.
//
// The scheme cancels the bias, and its leak through the gyro's scale factor
// and misalignment, over whole cycles only: mid-cycle the fit is off by more
// than its noise says (13.5 deg at a 1-sigma of 4.2 with the paper's 0.6 deg
// misalignment, a 15-minute budget ending 4 s into a turn). So once a whole
// cycle is in, the estimate is the fit over whole cycles only (the sums as
// they were at the last cycle end); before, over all data so far.
//
// Pure computation, no allocation.
#include "core/frames.hpp"

namespace rotahrs {

struct GyrocompassEstimate {
  bool valid = false;                // enough data for a fit (and a noise estimate), and the vehicle did not turn
  bool vehicle_turned = false;       // the rate found is not the Earth's: the vehicle turned meanwhile
  double heading_deg = 0.0;          // vehicle heading, compass, deg
  double sigma_deg = 180.0;          // its 1-sigma from the fit's covariance (noise from residuals) and the tilt, deg
  double averaged_s = 0.0;           // s of data in the fit
  double noise_rad_s_rthz = 0;       // angle random walk estimated from the data, rad/s/sqrt(Hz)
  int cycles = 0;                    // whole cycles whose scatter gave it (0: per-sample residuals)
  Vec3 w_ie_d_rad_s = Vec3::Zero();  // Earth rate in d
  Vec3 gyro_bias_b_rad_s = Vec3::Zero();
};

class Gyrocompass {
 public:
  // cycle_s: the table's rotation cycle (from home, where the data start); 0: no cycles.
  // latitude_rad: where the vehicle rests, which gives the Earth rate's
  // vertical and horizontal parts that the fit must find.
  explicit Gyrocompass(const Mat3& C_b_r = Mat3::Identity(), double cycle_s = 0.0, double latitude_rad = 0.0)
      : C_b_r_(C_b_r), cycle_s_(cycle_s), latitude_rad_(latitude_rad) {}
  void reset();
  // One gyro sample (mean rate over dt_s) and the table angles at the start
  // and end of its interval, and what they may be off by, rad. An interval
  // whose end is not exact is chained to the next; its start is the last
  // one's end unless after interrupt().
  void add(const Vec3& gyro_rad_s, const TableAngles& start, const TableAngles& end, double dt_s, bool end_exact = true,
           double start_error_rad = 0.0, double end_error_rad = 0.0);
  // The gyro or the table broke off (a gap, unknown angles): an open chain
  // is dropped and the next interval starts afresh.
  void interrupt();
  // A chain is open: the next interval continues it, whatever its start.
  bool chain_open() const { return chain_open_; }
  double averaged_s() const { return all_.dt_s; }
  // Whole cycles in the fit (from its start; any phase of the scheme will do).
  int cycles() const { return cycles_; }
  // Heading from the fit and the mean specific force in d (gravity: the
  // vertical); level_sigma_rad is the tilt's 1-sigma, whose error turns the
  // vertical Earth rate into a heading error.
  GyrocompassEstimate estimate(const Vec3& mean_f_d_m_s2, double level_sigma_rad) const;

 private:
  // One interval (or a chain of them) into the sums.
  void commit(const Mat3& C_b_d_start, const Mat3& rotation_b, const Mat3& C_b_d_end, const Mat3& sum_C_dt,
              double dt_s);

  // Weighted normal equations, weight dt: [sum dt I, sum dt C; sum dt C^T,
  // sum dt I], the right-hand side, and what the breaks left.
  struct Sums {
    double dt_s = 0.0;
    Mat3 C_dt = Mat3::Zero();
    Vec3 y_dt = Vec3::Zero();
    Vec3 Cty_dt = Vec3::Zero();
    double yy_dt = 0.0;
    long samples = 0;
    double break_error_rad = 0.0;  // sum of the angle errors left at breaks, rad
  };

  Mat3 C_b_r_;
  double cycle_s_;
  double latitude_rad_;
  // The open chain: its start, the gyro's rotation and the bias regressor so far.
  bool chain_open_ = false;
  Mat3 chain_C_b_d_start_ = Mat3::Identity();
  Mat3 chain_rotation_b_ = Mat3::Identity();
  Mat3 chain_sum_C_dt_ = Mat3::Zero();
  double chain_dt_s_ = 0.0;
  bool broken_ = false;            // interrupt() since the last committed interval
  double last_end_error_rad_ = 0;  // error bound of the last committed end angle, rad
  Sums all_;                       // every committed interval
  Sums whole_;                     // as all_ was at the last cycle end
  // The cycle in progress (sums of dt, dt y, dt A) and, over closed cycles k,
  // sum |S_y|^2 / T, sum S_A^T S_y / T, sum S_A^T S_A / T and the totals: the
  // scatter sum_k T_k |w_k - w|^2 of w_k = (S_y - S_A b) / T_k for any b.
  double cyc_dt_s_ = 0.0;
  Vec3 cyc_y_ = Vec3::Zero();
  Mat3 cyc_A_ = Mat3::Zero();
  int cycles_ = 0;
  double coverage_factor_ = 1.0;  // student_t_coverage_factor(3 cycles - 3), once per cycle, -
  double closed_dt_s_ = 0.0;
  Vec3 closed_y_ = Vec3::Zero();
  Mat3 closed_A_ = Mat3::Zero();
  double closed_yy_ = 0.0;
  Vec3 closed_Ay_ = Vec3::Zero();
  Mat3 closed_AA_ = Mat3::Zero();
};

// A fit's rate differs from the Earth's by more than this many of its
// 1-sigma (vertically, or in the horizontal magnitude), beside the gyro's
// scale factor (up to this fraction of the Earth rate): the vehicle turned.
inline constexpr double kGyrocompassTurnGateSigma = 4.0;
inline constexpr double kGyrocompassScaleAllowance = 0.01;

// How much wider than the estimated sigma a Student-t error with dof
// degrees of freedom must be called for as much of it to lie within 3 sigma
// as of a normal error (99.73 %): t_dof quantile at 0.99865 / 3, -.
double student_t_coverage_factor(double dof);

// The angle random walk limit of gyrocompassing: heading 1-sigma
// N / (Omega_ie cos(latitude) sqrt(T)), deg.
double gyrocompass_limit_deg(double gyro_noise_rad_s_rthz, double latitude_deg, double averaged_s);

// Why gyrocompassing cannot be done with these settings (nullptr: it can).
inline constexpr double kGyrocompassMaxLatitudeDeg = 80.0;
const char* gyrocompass_refusal(double latitude_deg, double budget_s, double target_sigma_deg = 0.0);

}  // namespace rotahrs
