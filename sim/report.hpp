#pragma once
// Study output: the paper-style table, JSON for scripts, CSV time series and
// gnuplot PNG figures.
#include <filesystem>
#include <iosfwd>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/study.hpp"

namespace rotahrs::sim {

void print_table(std::ostream& os, const StudyResult& r);
nlohmann::json to_json(const StudyResult& r);
// One CSV per study: t_s, then mean and sigma of each angle per mode.
void write_csv(const std::filesystem::path& file, const StudyResult& r);
// Writes <dir>/<name>.gp and runs gnuplot on it for <dir>/<name>.png.
// Returns an empty string on success, else why no figure was made.
std::string write_plot(const std::filesystem::path& dir, const StudyResult& r, const std::filesystem::path& csv);
// Gyrocompass studies (issue 13): the heading's 1-sigma while aligning
// against time, beside the limit N / (Omega cos(lat) sqrt(t)). The CSV has
// t_s, limit_deg, then per case the spread of the heading errors over the
// runs and the mean reported 1-sigma, rows up to the budget. Returns false
// (writing nothing) for a study that does not gyrocompass.
bool write_gyrocompass_sigma_csv(const std::filesystem::path& file, const StudyResult& r);
// Its log-log figure, <dir>/<name>-sigma.png; empty on success, else why not.
std::string write_gyrocompass_sigma_plot(const std::filesystem::path& dir, const StudyResult& r,
                                         const std::filesystem::path& csv);
// Runs gnuplot on a script; empty on success, else why (gnuplot's output).
std::string run_gnuplot(const std::filesystem::path& gp_script);

}  // namespace rotahrs::sim
