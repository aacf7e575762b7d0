#include "sim/study.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include "estimator/estimator_step.hpp"
#include "sensors/sim_rig.hpp"
#include "sim/calibration_run.hpp"

namespace rotahrs::sim {
namespace {

using Clock = std::chrono::steady_clock;

// What every run of one mode shares: the ideal IMU stream, the encoder
// readings and the truth at the output times. Computed once; the runs only
// add their own sensor errors.
struct Truth {
  std::vector<Vec3> gyro_rad_s;                // sample k covers (t_k, t_{k+1}]
  std::vector<Vec3> accel_m_s2;                // the same interval
  std::vector<TableAngles> encoder_at_sample;  // measured (quantised, delayed) at the end of sample k
  std::vector<Attitude> attitude;              // at output j
  TableAngles encoder_start;                   // measured at t = 0
  Attitude start;                              // vehicle attitude at t = 0
  long samples_per_output = 1;
  long samples_per_cycle = 1;
};

Truth make_truth(const Scenario& sc, TableMode mode) {
  const motor::Sequencer seq(sc.scheme);
  const sensors::SimRig rig(
      sc.rig, sensors::VehicleMotion(sc.motion),
      mode == TableMode::kRotating ? sensors::table_following(seq) : sensors::table_held_at_zero());
  const double dt = sc.dt_s();
  const long n = std::lround(sc.duration_s / dt);
  Truth tr;
  tr.samples_per_output = std::max(1L, std::lround(sc.output_interval_s / dt));
  tr.samples_per_cycle = std::max(1L, std::lround(sc.scheme.cycle_s() / dt));
  const auto un = static_cast<std::size_t>(n);
  tr.gyro_rad_s.resize(un);
  tr.accel_m_s2.resize(un);
  tr.encoder_at_sample.resize(un);
  for (long k = 0; k < n; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const sensors::IdealImu imu = rig.ideal_imu(static_cast<double>(k) * dt, static_cast<double>(k + 1) * dt);
    tr.gyro_rad_s[uk] = imu.gyro_rad_s;
    tr.accel_m_s2[uk] = imu.accel_m_s2;
    tr.encoder_at_sample[uk] = rig.encoder_angles(static_cast<double>(k + 1) * dt, sc.encoder);
  }
  tr.encoder_start = rig.encoder_angles(0.0, sc.encoder);
  tr.start = attitude_from_dcm(rig.at(0.0).C_d_n);
  for (long k = tr.samples_per_output; k <= n; k += tr.samples_per_output)
    tr.attitude.push_back(attitude_from_dcm(rig.at(static_cast<double>(k) * dt).C_d_n));
  return tr;
}

std::int64_t sample_end_ns(std::size_t k, double dt_s) { return std::llround(static_cast<double>(k + 1) * dt_s * 1e9); }

// One case of a study: what the estimator runs with.
struct Case {
  TableMode mode = TableMode::kRotating;
  Compensation compensation = Compensation::kAssumed;
  Mat3 C_b_r_assumed = Mat3::Identity();
  bool gyro_cal = false;
  FilterKind filter = FilterKind::kPaper;
};

// The first navigating record of a run: heading error and reported 1-sigma.
struct AlignedAt {
  bool reached = false;
  double t_s = 0.0, heading_error_deg = 0.0, heading_sigma_deg = 0.0;
};

// One run: errors and reported 1-sigmas (deg) at each output time, written
// to error[angle][j] and sigma[angle][j].
void run_once(const Scenario& sc, const Truth& tr, const Case& c, std::uint64_t run_seed, std::array<double*, 3> error,
              std::array<double*, 3> sigma, AlignedAt& aligned) {
  sensors::TriadErrorModel gyro(sc.gyro, sensors::derive_seed(run_seed, 1));
  sensors::TriadErrorModel accel(sc.accel, sensors::derive_seed(run_seed, 2));
  Navigator nav(study_navigator_settings(sc, c.C_b_r_assumed, c.gyro_cal, c.filter, tr.start, tr.samples_per_output));
  const double dt = sc.dt_s();
  // The encoders' reading at t = 0 brackets the first sample's interval.
  nav.add_encoder({0, tr.encoder_start});
  const motor::Sequencer scheme(sc.scheme);
  std::size_t j = 0;
  const bool rotating = c.mode == TableMode::kRotating;
  for (std::size_t k = 0; k < tr.gyro_rad_s.size(); ++k) {
    const std::int64_t t_ns = sample_end_ns(k, dt);
    // One sample a pass through the daemon's own pass function.
    const auto cycles = rotating ? static_cast<std::uint32_t>((static_cast<long>(k) + 1) / tr.samples_per_cycle) : 0u;
    bool encoder_given = false, imu_given = false;
    // The scheme as the motor thread would command it, from home at t = 0.
    const TableSegment commanded = rotating ? scheme.segment(static_cast<double>(t_ns) * 1e-9, 0) : TableSegment{};
    estimator_step(
        nav, TableStatus{rotating, cycles, commanded},
        [&](EncoderSample& e) {
          if (encoder_given) return false;
          e = {t_ns, tr.encoder_at_sample[k]};
          return encoder_given = true;
        },
        [&](ImuSample& s) {
          if (imu_given) return false;
          s.t_ns = t_ns;
          s.gyro_rad_s = gyro.apply(tr.gyro_rad_s[k], dt);
          s.accel_m_s2 = accel.apply(tr.accel_m_s2[k], dt);
          return imu_given = true;
        },
        [](const ImuSample&, bool) {},
        [&](const NavOutput& o) {
          if (j >= tr.attitude.size()) return;
          const Attitude& truth = tr.attitude[j];
          error[0][j] = o.pitch_deg - truth.pitch_deg;
          error[1][j] = o.roll_deg - truth.roll_deg;
          error[2][j] = wrap_deg_180(o.heading_deg - truth.heading_deg);
          for (std::size_t a = 0; a < 3; ++a) sigma[a][j] = o.sigma_deg[a];
          if (o.state == NavState::kNavigating && !aligned.reached)
            aligned = {true, static_cast<double>(o.t_ns) * 1e-9, error[2][j], o.sigma_deg[2]};
          ++j;
        });
  }
}

}  // namespace

NavigatorSettings study_navigator_settings(const Scenario& sc, const Mat3& C_b_r_assumed, bool gyro_cal,
                                           FilterKind filter, const Attitude& start, long samples_per_output) {
  NavigatorSettings n;
  n.imu_rate_hz = sc.sample_rate_hz;
  n.encoder_resolution_deg = sc.encoder.resolution_deg;
  n.table_accel_max_rad_s2 = sc.scheme.accel_max_rad_s2();
  n.table_tracking_deg = 0.0;  // the simulated table follows its scheme exactly
  // The paper starts from its calibrated turntable's attitude: error zero.
  n.initial_attitude = InitialAttitude::kGiven;
  n.given_attitude = start;
  n.heading_known = true;
  if (sc.heading_source == InitialHeading::kGyrocompass) {
    // As the daemon does: level over whole cycles from home, north from the Earth rate.
    n.initial_attitude = InitialAttitude::kLevel;
    n.level_window_s = sc.scheme.cycle_s();
    n.heading_known = false;
    n.heading_source = InitialHeading::kGyrocompass;
    n.gyrocompass_budget_s = sc.gyrocompass_budget_s;
    n.gyrocompass_target_sigma_deg = sc.gyrocompass_target_sigma_deg;
  }
  n.gyro_cal = gyro_cal;
  n.output_decimation = static_cast<int>(samples_per_output);
  n.gyro_noise_rad_s_rthz = sc.gyro.noise_density;
  n.gyro_bias_rad_s = sc.gyro.bias.cwiseAbs().maxCoeff();
  n.ahrs.strapdown.latitude_deg = sc.rig.latitude_deg;
  n.ahrs.C_b_r = C_b_r_assumed;
  // The filter is told the sensor specification the simulator draws from.
  n.filter = filter;
  n.accel_noise_m_s2_rthz = sc.accel.noise_density;
  n.accel_bias_m_s2 = sc.accel.bias.cwiseAbs().maxCoeff();
  n.ekf.gyro_bias_drift_rad_s = sc.gyro.drift_sigma;
  n.ekf.gyro_bias_tau_s = sc.gyro.drift_tau_s;
  const Mat3 dK_abs = sc.gyro.dK.cwiseAbs();
  n.ekf.scale_factor_sigma = std::max(dK_abs.diagonal().maxCoeff(), 1e-6);
  n.ekf.misalignment_sigma_rad = std::max((dK_abs - Mat3(dK_abs.diagonal().asDiagonal())).maxCoeff(), 1e-6);
  n.ekf.scale_misalignment_sigma_calibrated = std::max(n.ekf.scale_factor_sigma, n.ekf.misalignment_sigma_rad);
  // The scenario's own [ekf] keys win (both structs list the same fields in order).
  std::vector<double*> fields;
  for_each_field(n.ekf, [&](const char*, double& value) { fields.push_back(&value); });
  std::size_t i = 0;
  for_each_field(sc.ekf, [&](const char* name, double value) {
    if (sc.ekf_given.count(name)) *fields[i] = value;
    ++i;
  });
  return n;
}

namespace {

AngleSummary summarise(const std::vector<double>& t, const std::vector<double>& mean, const std::vector<double>& sigma,
                       double cycle_s) {
  AngleSummary s;
  const std::size_t n = mean.size();
  if (n == 0) return s;
  double sum = 0.0, sum2 = 0.0;
  s.max = -std::numeric_limits<double>::infinity();
  s.min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    sum += mean[i];
    s.max = std::max(s.max, mean[i]);
    s.min = std::min(s.min, mean[i]);
    s.sigma_max = std::max(s.sigma_max, sigma[i]);
    s.sigma_mean += sigma[i] / static_cast<double>(n);
  }
  s.mean = sum / static_cast<double>(n);
  for (double v : mean) sum2 += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(sum2 / static_cast<double>(n));
  s.sigma_final = sigma.back();
  s.final_error = mean.back();

  const auto cycles = static_cast<long>(std::floor(t.back() / cycle_s + 1e-9));
  s.first_cycle_peak = s.last_cycle_peak = std::numeric_limits<double>::quiet_NaN();
  if (cycles >= 2) {
    s.first_cycle_peak = s.last_cycle_peak = 0.0;
    const double last_start = (static_cast<double>(cycles) - 1.0) * cycle_s;
    for (std::size_t i = 0; i < n; ++i) {
      if (t[i] <= cycle_s + 1e-9) s.first_cycle_peak = std::max(s.first_cycle_peak, std::abs(mean[i]));
      if (t[i] > last_start + 1e-9 && t[i] <= last_start + cycle_s + 1e-9)
        s.last_cycle_peak = std::max(s.last_cycle_peak, std::abs(mean[i]));
    }
  }
  return s;
}

Consistency consistency_of(const std::vector<std::vector<double>>& errors,
                           const std::vector<std::vector<double>>& sigmas, std::size_t offset, std::size_t m,
                           std::size_t first_after_cycle) {
  Consistency c;
  double n = 0.0, sum_sq = 0.0, sigma_end = 0.0;
  for (std::size_t r = 0; r < errors.size(); ++r) {
    for (std::size_t j = 0; j < m; ++j) {
      const double e = errors[r][offset + j], sg = sigmas[r][offset + j];
      const double ratio = sg > 0.0 ? e / sg : std::numeric_limits<double>::infinity();
      c.nees += ratio * ratio;
      c.inside_1sigma += std::abs(e) <= sg ? 1.0 : 0.0;
      c.beyond_3sigma += std::abs(e) > 3.0 * sg ? 1.0 : 0.0;
      sum_sq += e * e;
      c.peak_deg = std::max(c.peak_deg, std::abs(e));
      if (j >= first_after_cycle) c.peak_after_first_cycle_deg = std::max(c.peak_after_first_cycle_deg, std::abs(e));
      n += 1.0;
    }
    if (m > 0) sigma_end += sigmas[r][offset + m - 1];
  }
  if (n > 0.0) {
    c.nees /= n;
    c.inside_1sigma /= n;
    c.beyond_3sigma /= n;
    c.rms_deg = std::sqrt(sum_sq / n);
    c.sigma_end_deg = sigma_end / static_cast<double>(errors.size());
  }
  return c;
}

AlignmentSummary summarise_alignment(const std::vector<AlignedAt>& runs) {
  AlignmentSummary a;
  a.present = true;
  double sum = 0.0, sum_sigma2 = 0.0;
  for (const AlignedAt& r : runs) {
    if (!r.reached) continue;
    ++a.runs_aligned;
    a.aligned_s += r.t_s;
    sum += r.heading_error_deg;
    a.reported_sigma_deg += r.heading_sigma_deg;
    sum_sigma2 += r.heading_sigma_deg * r.heading_sigma_deg;
    const double ratio = r.heading_error_deg / r.heading_sigma_deg;
    a.nees += ratio * ratio;
    a.beyond_3sigma += std::abs(ratio) > 3.0 ? 1.0 : 0.0;
  }
  if (a.runs_aligned == 0) return a;
  const double n = a.runs_aligned;
  a.aligned_s /= n;
  a.mean_error_deg = sum / n;
  a.reported_sigma_deg /= n;
  a.reported_sigma_rms_deg = std::sqrt(sum_sigma2 / n);
  a.nees /= n;
  a.beyond_3sigma /= n;
  double s2 = 0.0;
  for (const AlignedAt& r : runs)
    if (r.reached) s2 += (r.heading_error_deg - a.mean_error_deg) * (r.heading_error_deg - a.mean_error_deg);
  a.spread_deg = a.runs_aligned > 1 ? std::sqrt(s2 / (n - 1.0)) : 0.0;
  return a;
}

// The runs of one case, in parallel, and their statistics.
ModeResult run_case(const Scenario& sc, const Truth& tr, const Case& c, const std::string& label, int jobs,
                    const RunOptions& options, std::mutex& progress_mutex) {
  const std::size_t m = tr.attitude.size();
  const auto runs = static_cast<std::size_t>(sc.runs);
  // errors[run][angle * m + j]: each run writes only its own row, so the
  // aggregate does not depend on which thread ran what.
  std::vector<std::vector<double>> errors(runs, std::vector<double>(3 * m));
  std::vector<std::vector<double>> sigmas(runs, std::vector<double>(3 * m));
  std::vector<AlignedAt> aligned(runs);
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  auto worker = [&] {
    for (std::size_t r; (r = next.fetch_add(1)) < runs;) {
      double* e = errors[r].data();
      double* sg = sigmas[r].data();
      run_once(sc, tr, c, sensors::derive_seed(sc.seed, r), {e, e + m, e + 2 * m}, {sg, sg + m, sg + 2 * m},
               aligned[r]);
      const int d = ++done;
      if (options.progress) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        options.progress(label, d, sc.runs);
      }
    }
  };
  std::vector<std::thread> pool;
  const int n_threads = std::min<int>(jobs, sc.runs);
  for (int i = 1; i < n_threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();

  ModeResult mr;
  mr.mode = c.mode;
  mr.compensation = c.compensation;
  mr.gyro_cal = c.gyro_cal;
  mr.filter = c.filter;
  mr.label = label;
  for (std::size_t j = 0; j < m; ++j)
    mr.t_s.push_back(static_cast<double>((j + 1) * static_cast<std::size_t>(tr.samples_per_output)) * sc.dt_s());
  for (std::size_t a = 0; a < 3; ++a) {
    auto& mean = mr.mean_deg[a];
    auto& sigma = mr.sigma_deg[a];
    auto& reported = mr.reported_sigma_deg[a];
    mean.assign(m, 0.0);
    sigma.assign(m, 0.0);
    reported.assign(m, 0.0);
    for (std::size_t j = 0; j < m; ++j) {
      double s = 0.0, s2 = 0.0, rep = 0.0;
      for (std::size_t r = 0; r < runs; ++r) {
        s += errors[r][a * m + j];
        rep += sigmas[r][a * m + j];
      }
      const double mu = s / static_cast<double>(runs);
      for (std::size_t r = 0; r < runs; ++r) s2 += (errors[r][a * m + j] - mu) * (errors[r][a * m + j] - mu);
      mean[j] = mu;
      // Sample standard deviation across runs (n - 1).
      sigma[j] = runs > 1 ? std::sqrt(s2 / static_cast<double>(runs - 1)) : 0.0;
      reported[j] = rep / static_cast<double>(runs);
    }
    mr.summary[a] = summarise(mr.t_s, mean, sigma, sc.scheme.cycle_s());
    const auto first_after_cycle = static_cast<std::size_t>(
        std::lower_bound(mr.t_s.begin(), mr.t_s.end(), sc.scheme.cycle_s() + 1e-9) - mr.t_s.begin());
    mr.consistency[a] = consistency_of(errors, sigmas, a * m, m, first_after_cycle);
  }
  if (sc.heading_source == InitialHeading::kGyrocompass) {
    mr.alignment = summarise_alignment(aligned);
    mr.alignment.limit_deg = gyrocompass_limit_deg(sc.gyro.noise_density, sc.rig.latitude_deg, sc.gyrocompass_budget_s);
  }
  return mr;
}

}  // namespace

StudyResult run_study(const Scenario& sc, const RunOptions& options) {
  StudyResult result;
  result.scenario = sc;
  const int jobs =
      options.jobs > 0 ? options.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::mutex progress_mutex;

  const bool needs_calibration =
      std::find(sc.compensations.begin(), sc.compensations.end(), Compensation::kCalibrated) != sc.compensations.end();
  if (needs_calibration) result.calibration = simulate_installation_calibration(sc, sc.seed).result;

  for (const TableMode mode : sc.modes) {
    auto t0 = Clock::now();
    const Truth tr = make_truth(sc, mode);
    auto t1 = Clock::now();
    result.truth_s += std::chrono::duration<double>(t1 - t0).count();
    for (const Compensation comp : sc.compensations) {
      for (const bool gcal : sc.gyro_cal) {
        for (const FilterKind filter : sc.filters) {
          const Case c{mode, comp, comp == Compensation::kCalibrated ? result.calibration->C_b_r : sc.C_b_r_assumed,
                       gcal, filter};
          const std::string label = std::string(to_string(mode)) + (comp == Compensation::kCalibrated ? "+cal" : "") +
                                    (gcal ? "+gcal" : "") + (filter == FilterKind::kEkf ? "+ekf" : "");
          t1 = Clock::now();
          result.modes.push_back(run_case(sc, tr, c, label, jobs, options, progress_mutex));
          result.runs_s += std::chrono::duration<double>(Clock::now() - t1).count();
        }
      }
    }
  }
  return result;
}

}  // namespace rotahrs::sim
