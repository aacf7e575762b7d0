#include "sim/report.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "estimator/gyrocompass.hpp"

namespace rotahrs::sim {
namespace fs = std::filesystem;

namespace {
std::string f3(double v) {
  if (std::isnan(v)) return "-";
  std::ostringstream o;
  o << std::fixed << std::setprecision(3) << v;
  return o.str();
}
}  // namespace

void print_table(std::ostream& out, const StudyResult& r) {
  // A private stream: no format flags leak into or out of the caller's.
  std::ostringstream os;
  const Scenario& sc = r.scenario;
  os << "scenario " << sc.name << ": " << sc.description << "\n"
     << "  " << sc.duration_s << " s at " << sc.sample_rate_hz << " Hz, " << sc.runs << " run(s), seed " << sc.seed
     << ", latitude " << sc.rig.latitude_deg << " deg, cycle " << sc.scheme.cycle_s() << " s\n";
  os << (sc.runs > 1
             ? "  errors in deg; statistics over time of the mean of all runs; sigma = 1-sigma envelope across runs\n"
             : "  errors in deg; statistics over time\n");
  os << "  " << std::left << std::setw(9) << "angle" << std::setw(14) << "case" << std::right << std::setw(9) << "mean"
     << std::setw(9) << "STD" << std::setw(9) << "max" << std::setw(9) << "min" << std::setw(9) << "final"
     << std::setw(10) << "cyc1 pk" << std::setw(10) << "last pk";
  if (sc.runs > 1) os << std::setw(10) << "sig end" << std::setw(10) << "sig max";
  os << "\n";
  for (int a = 0; a < 3; ++a) {
    for (const ModeResult& m : r.modes) {
      const AngleSummary& s = m.summary[a];
      os << "  " << std::left << std::setw(9) << kAngleNames[a] << std::setw(14) << m.label << std::right
         << std::setw(9) << f3(s.mean) << std::setw(9) << f3(s.std) << std::setw(9) << f3(s.max) << std::setw(9)
         << f3(s.min) << std::setw(9) << f3(s.final_error) << std::setw(10) << f3(s.first_cycle_peak) << std::setw(10)
         << f3(s.last_cycle_peak);
      if (sc.runs > 1) os << std::setw(10) << f3(s.sigma_final) << std::setw(10) << f3(s.sigma_max);
      os << "\n";
      const auto ref = sc.reference.find(m.mode);
      if (ref != sc.reference.end() && m.compensation == Compensation::kAssumed && !m.gyro_cal) {
        const auto it = ref->second.by_angle.find(kAngleNames[a]);
        if (it != ref->second.by_angle.end()) {
          os << "  " << std::left << std::setw(9) << "" << std::setw(14) << "  (paper)" << std::right;
          for (double v : it->second) os << std::setw(9) << f3(v);
          os << "\n";
        }
      }
    }
  }
  // The paper's headline: rotation makes the error at least 5 times smaller.
  const ModeResult* rot = nullptr;
  const ModeResult* fix = nullptr;
  for (const auto& m : r.modes)
    if (m.compensation == Compensation::kAssumed && !m.gyro_cal) (m.mode == TableMode::kRotating ? rot : fix) = &m;
  if (rot && fix) {
    os << "  peak |error| fixed / rotating:";
    for (int a = 0; a < 3; ++a) {
      const double pr = std::max(std::abs(rot->summary[a].max), std::abs(rot->summary[a].min));
      const double pf = std::max(std::abs(fix->summary[a].max), std::abs(fix->summary[a].min));
      os << " " << kAngleNames[a] << " " << std::setprecision(3) << (pr > 0 ? pf / pr : 0.0);
    }
    os << "\n";
  }
  if (r.calibration) {
    const InstallCalibrationResult& c = *r.calibration;
    os << "  installation calibration (simulated procedure): C_b_r angles " << std::setprecision(4)
       << c.euler.pitch_rad * kRadToDeg << ", " << c.euler.roll_rad * kRadToDeg << ", " << c.euler.yaw_rad * kRadToDeg
       << " deg; " << c.verdict << "\n";
  }
  // Oscillation range (max - min) per case, the figure the paper's Figs. 10/11 compare.
  if (r.modes.size() > sc.modes.size()) {
    os << "  oscillation range (max - min), deg:";
    for (const auto& m : r.modes) {
      os << "  " << m.label;
      for (int a = 0; a < 3; ++a) os << " " << f3(m.summary[a].max - m.summary[a].min);
    }
    os << "\n";
  }
  // The estimator's own 1-sigma against its errors over all runs and times:
  // NEES 1 and 68 % inside 1-sigma when it is honest; beyond 3-sigma must be rare.
  os << "  error vs reported 1-sigma (all runs, all times), deg:\n"
     << "  " << std::left << std::setw(9) << "angle" << std::setw(22) << "case" << std::right << std::setw(9) << "RMS"
     << std::setw(9) << "peak" << std::setw(10) << "pk>cyc1" << std::setw(10) << "sig end" << std::setw(9) << "NEES"
     << std::setw(9) << "in 1sg" << std::setw(9) << ">3sg"
     << "\n";
  for (int a = 0; a < 3; ++a) {
    for (const ModeResult& m : r.modes) {
      const Consistency& c = m.consistency[a];
      os << "  " << std::left << std::setw(9) << kAngleNames[a] << std::setw(22) << m.label << std::right
         << std::setw(9) << f3(c.rms_deg) << std::setw(9) << f3(c.peak_deg) << std::setw(10)
         << f3(c.peak_after_first_cycle_deg) << std::setw(10) << f3(c.sigma_end_deg) << std::setw(9) << f3(c.nees)
         << std::setw(9) << f3(c.inside_1sigma) << std::setw(9) << f3(c.beyond_3sigma) << "\n";
    }
  }
  // Gyrocompassing: the heading when navigation starts against the ARW limit.
  bool header = false;
  for (const ModeResult& m : r.modes) {
    const AlignmentSummary& al = m.alignment;
    if (!al.present) continue;
    if (!header) {
      os << "  gyrocompass: heading at navigation start over the runs (budget " << sc.gyrocompass_budget_s
         << " s, limit = N / (Omega cos(lat) sqrt(budget))), deg:\n"
         << "  " << std::left << std::setw(22) << "case" << std::right << std::setw(8) << "runs" << std::setw(10)
         << "at s" << std::setw(10) << "limit" << std::setw(10) << "1sg ach" << std::setw(10) << "ach/lim"
         << std::setw(10) << "mean err" << std::setw(10) << "mean/1sg" << std::setw(10) << "sg rep" << std::setw(10)
         << "rep/ach" << std::setw(9) << "NEES" << std::setw(9) << ">3sg"
         << "\n";
      header = true;
    }
    os << "  " << std::left << std::setw(22) << m.label << std::right << std::setw(8) << al.runs_aligned
       << std::setw(10) << f3(al.aligned_s) << std::setw(10) << f3(al.limit_deg) << std::setw(10) << f3(al.spread_deg)
       << std::setw(10) << f3(al.spread_deg / al.limit_deg) << std::setw(10) << f3(al.mean_error_deg) << std::setw(10)
       << f3(al.mean_error_deg / al.spread_deg) << std::setw(10) << f3(al.reported_sigma_deg) << std::setw(10)
       << f3(al.reported_sigma_deg / al.spread_deg) << std::setw(9) << f3(al.nees) << std::setw(9)
       << f3(al.beyond_3sigma) << "\n";
  }
  os << "  wall time: truth " << std::setprecision(3) << r.truth_s << " s, runs " << r.runs_s << " s\n";
  out << os.str();
}

nlohmann::json to_json(const StudyResult& r) {
  const Scenario& sc = r.scenario;
  nlohmann::json j;
  j["scenario"] = sc.name;
  j["description"] = sc.description;
  j["duration_s"] = sc.duration_s;
  j["sample_rate_hz"] = sc.sample_rate_hz;
  j["runs"] = sc.runs;
  j["seed"] = sc.seed;
  j["latitude_deg"] = sc.rig.latitude_deg;
  j["cycle_s"] = sc.scheme.cycle_s();
  j["wall_truth_s"] = r.truth_s;
  j["wall_runs_s"] = r.runs_s;
  if (r.calibration) {
    const InstallCalibrationResult& c = *r.calibration;
    j["calibration"] = {
        {"euler_deg", {c.euler.pitch_rad * kRadToDeg, c.euler.roll_rad * kRadToDeg, c.euler.yaw_rad * kRadToDeg}},
        {"residual_deg", c.residual_deg},
        {"verdict", c.verdict}};
  }
  auto num = [](double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
  for (const ModeResult& m : r.modes) {
    nlohmann::json jm;
    for (int a = 0; a < 3; ++a) {
      const AngleSummary& s = m.summary[a];
      jm[kAngleNames[a]] = {{"mean_deg", s.mean},
                            {"std_deg", s.std},
                            {"max_deg", s.max},
                            {"min_deg", s.min},
                            {"final_deg", s.final_error},
                            {"sigma_final_deg", s.sigma_final},
                            {"sigma_max_deg", s.sigma_max},
                            {"sigma_mean_deg", s.sigma_mean},
                            {"first_cycle_peak_deg", num(s.first_cycle_peak)},
                            {"last_cycle_peak_deg", num(s.last_cycle_peak)}};
      const Consistency& c = m.consistency[a];
      jm[kAngleNames[a]]["consistency"] = {{"rms_deg", c.rms_deg},
                                           {"peak_deg", c.peak_deg},
                                           {"peak_after_first_cycle_deg", c.peak_after_first_cycle_deg},
                                           {"sigma_end_deg", c.sigma_end_deg},
                                           {"nees", num(c.nees)},
                                           {"inside_1sigma", c.inside_1sigma},
                                           {"beyond_3sigma", c.beyond_3sigma}};
    }
    if (m.alignment.present) {
      const AlignmentSummary& al = m.alignment;
      jm["gyrocompass"] = {{"runs_aligned", al.runs_aligned},
                           {"aligned_s", al.aligned_s},
                           {"limit_deg", al.limit_deg},
                           {"spread_deg", al.spread_deg},
                           {"mean_error_deg", al.mean_error_deg},
                           {"reported_sigma_deg", al.reported_sigma_deg},
                           {"reported_sigma_rms_deg", al.reported_sigma_rms_deg},
                           {"nees", num(al.nees)},
                           {"beyond_3sigma", al.beyond_3sigma}};
    }
    j["modes"][m.label] = jm;
  }
  return j;
}

void write_csv(const fs::path& file, const StudyResult& r) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file.string());
  out << "t_s";
  for (const auto& m : r.modes)
    for (const char* a : kAngleNames)
      out << "," << m.label << "_" << a << "_mean_deg," << m.label << "_" << a << "_sigma_deg";
  out << "\n" << std::setprecision(9);
  const std::size_t n = r.modes.empty() ? 0 : r.modes.front().t_s.size();
  for (std::size_t i = 0; i < n; ++i) {
    out << r.modes.front().t_s[i];
    for (const auto& m : r.modes)
      for (int a = 0; a < 3; ++a) out << "," << m.mean_deg[a][i] << "," << m.sigma_deg[a][i];
    out << "\n";
  }
  if (!out.flush()) throw std::runtime_error("write failed: " + file.string());
}

bool write_gyrocompass_sigma_csv(const fs::path& file, const StudyResult& r) {
  const Scenario& sc = r.scenario;
  if (sc.heading_source != InitialHeading::kGyrocompass || r.modes.empty()) return false;
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file.string());
  out << "t_s,limit_deg";
  for (const auto& m : r.modes) out << "," << m.label << "_heading_spread_deg," << m.label << "_heading_reported_deg";
  out << "\n" << std::setprecision(9);
  const std::vector<double>& t_s = r.modes.front().t_s;
  // While aligning the heading is the fit so far: up to the budget. Where
  // no run has one yet (1-sigma 180 in all) there is no spread to give:
  // nan, which gnuplot leaves out.
  for (std::size_t i = 0; i < t_s.size() && t_s[i] <= sc.gyrocompass_budget_s + 1e-9; ++i) {
    out << t_s[i] << "," << gyrocompass_limit_deg(sc.gyro.noise_density, sc.rig.latitude_deg, t_s[i]);
    for (const auto& m : r.modes) {
      if (m.reported_sigma_deg[2][i] >= 180.0)
        out << ",nan";
      else
        out << "," << m.sigma_deg[2][i];
      out << "," << m.reported_sigma_deg[2][i];
    }
    out << "\n";
  }
  if (!out.flush()) throw std::runtime_error("write failed: " + file.string());
  return true;
}

std::string write_gyrocompass_sigma_plot(const fs::path& dir, const StudyResult& r, const fs::path& csv) {
  const fs::path gp = dir / (r.scenario.name + "-sigma.gp");
  const fs::path png = dir / (r.scenario.name + "-sigma.png");
  {
    std::ofstream g(gp);
    if (!g) return "cannot write " + gp.string();
    // Log-log: the limit falls as 1 / sqrt(t), a straight line. Before two
    // whole cycles the reported 1-sigma comes from per-sample residuals
    // (docs/estimator.md sec. 8.2): far above it, honestly.
    g << "set terminal pngcairo size 900,600 font ',10'\n"
      << "set output '" << png.string() << "'\n"
      << "set datafile separator ','\nset key top right\nset grid\nset logscale xy\n"
      << "set title '" << r.scenario.name << ": heading 1-sigma while aligning (" << r.scenario.runs << " runs)'\n"
      << "set xlabel 'time averaged (s)'\nset ylabel 'heading 1-sigma (deg)'\nset yrange [:180]\n"
      << "plot '" << csv.string()
      << "' every ::1 using 1:2 with lines lw 2 lc rgb 'black' title 'limit N / (Omega cos(lat) sqrt(t))'";
    int col = 3;
    for (const auto& m : r.modes) {
      g << ", '' every ::1 using 1:" << col << " with linespoints title '" << m.label << " spread of the errors'"
        << ", '' every ::1 using 1:" << col + 1 << " with lines dt 2 title '" << m.label << " reported'";
      col += 2;
    }
    g << "\n";
  }
  return run_gnuplot(gp);
}

std::string write_plot(const fs::path& dir, const StudyResult& r, const fs::path& csv) {
  const std::string name = r.scenario.name;
  const fs::path gp = dir / (name + ".gp");
  const fs::path png = dir / (name + ".png");
  {
    std::ofstream g(gp);
    if (!g) return "cannot write " + gp.string();
    // Like the paper's figures: one panel per angle, both modes; dashed
    // 1-sigma envelope when there are several runs.
    g << "set terminal pngcairo size 1000,900 font ',10'\n"
      << "set output '" << png.string() << "'\n"
      << "set datafile separator ','\nset key outside right top\nset grid\n"
      << "set multiplot layout 3,1 title '" << name << " (" << r.scenario.runs << " run(s))'\n";
    for (int a = 0; a < 3; ++a) {
      g << "set ylabel '" << kAngleNames[a] << " error (deg)'\n";
      if (a == 2) g << "set xlabel 'time (s)'\n";
      g << "plot ";
      int col = 2;
      bool first = true;
      for (const auto& m : r.modes) {
        const int c = col + 2 * a;
        const std::string& mode = m.label;
        g << (first ? "" : ", ") << "'" << csv.string() << "' every ::1 using 1:" << c << " with lines lw 1.5 title '"
          << mode << "'";
        if (r.scenario.runs > 1) {
          g << ", '' every ::1 using 1:($" << c << "+$" << c + 1 << ") with lines dt 2 lc rgb 'gray40' title '" << mode
            << " +1 sigma'"
            << ", '' every ::1 using 1:($" << c << "-$" << c + 1 << ") with lines dt 2 lc rgb 'gray40' notitle";
        }
        first = false;
        col += 6;
      }
      g << "\n";
    }
    g << "unset multiplot\n";
  }
  return run_gnuplot(gp);
}

std::string run_gnuplot(const fs::path& gp) {
  const std::string cmd = "gnuplot '" + gp.string() + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "cannot run gnuplot";
  std::string output;
  char buf[256];
  while (fgets(buf, sizeof buf, p)) output += buf;
  const int rc = pclose(p);
  if (rc != 0) return "gnuplot failed (is gnuplot-nox installed?): " + output;
  return {};
}

}  // namespace rotahrs::sim
