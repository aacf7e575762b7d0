#include "daemon/replay_backends.hpp"

#include <time.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "record/log_reader.hpp"
#include "record/log_writer.hpp"

namespace rotahrs::daemon {
namespace {

void sleep_until_ns(std::int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

double wrap_pi(double a) { return std::remainder(a, 2.0 * kPi); }

}  // namespace

std::shared_ptr<const ReplayLog> load_replay_log(const std::string& path, std::int64_t t0_ns) {
  std::vector<std::filesystem::path> files;
  if (path.ends_with(".rlog"))
    files.emplace_back(path);
  else
    files = record::log_files(path);
  if (files.empty()) throw std::runtime_error("replay.log: no record log " + path + ".000000.rlog (nor a .rlog file)");
  auto log = std::make_shared<ReplayLog>();
  record::LogReader reader(files);
  std::optional<std::int64_t> zero_ns;
  while (const std::optional<record::Record> r = reader.next()) {
    if (const auto* ns = std::get_if<record::NavSettingsRecord>(&*r); ns && !zero_ns) zero_ns = ns->t_ns;
    if (const auto* s = std::get_if<ImuSample>(&*r)) log->imu.push_back(*s);
    if (const auto* e = std::get_if<EncoderSample>(&*r)) log->encoder.push_back(*e);
  }
  for (const record::LogIssue& i : reader.issues()) spdlog::warn("replay log: {}", i.describe());
  log->issues = reader.issue_count();
  if (log->imu.empty()) throw std::runtime_error("replay.log: " + path + " holds no IMU samples");
  // A log without its first file has no settings record: its first sample is time zero.
  const std::int64_t shift = t0_ns - zero_ns.value_or(log->imu.front().t_ns);
  for (auto& s : log->imu) s.t_ns += shift;
  for (auto& e : log->encoder) e.t_ns += shift;
  spdlog::info("replay log {}: {} IMU and {} encoder samples, {:.1f} s, {} corrupt spans skipped", path,
               log->imu.size(), log->encoder.size(),
               static_cast<double>(log->imu.back().t_ns - log->imu.front().t_ns) * 1e-9, log->issues);
  return log;
}

ImuSource::Result ReplayImu::wait_sample(ImuSample& out) {
  stats_.iterations.fetch_add(1, std::memory_order_relaxed);
  if (next_ >= log_->imu.size()) {
    sleep_until_ns(monotonic_ns() + 10'000'000);
    return Result::kNone;
  }
  out = log_->imu[next_++];
  sleep_until_ns(out.t_ns);  // a sample is only "measured" at its own time
  const std::int64_t late = monotonic_ns() - out.t_ns;
  if (late > stats_.max_late_ns.load(std::memory_order_relaxed))
    stats_.max_late_ns.store(late, std::memory_order_relaxed);
  return Result::kSample;
}

void ReplayTable::command(const motor::GimbalState& cmd, std::int64_t t_ns) {
  (void)t_ns;
  commanded_ = cmd.angles;
  if (following_commands_ || !have_recorded_) return;
  const double off_deg = std::max(std::abs(wrap_pi(cmd.angles.outer_z_rad - last_recorded_.angles.outer_z_rad)),
                                  std::abs(wrap_pi(cmd.angles.inner_y_rad - last_recorded_.angles.inner_y_rad))) *
                         kRadToDeg;
  if (off_deg > divergence_deg_) following_commands_ = true;
}

bool ReplayTable::read_encoders(EncoderSample& out) {
  const std::int64_t now = monotonic_ns();
  if (following_commands_ || (next_ >= log_->encoder.size() && have_recorded_)) {
    out = {now, commanded_};
    return true;
  }
  // The oldest recorded sample that is due, not the newest: a motor tick
  // that finds two due (its phase differs from the recording's) must not
  // drop one, or the estimator interpolates the table angle over a gap the
  // live run did not have. The backlog drains at ticks with none due (at
  // most a period late; motor.rate_hz above the recorded rate drains it at
  // once).
  if (next_ >= log_->encoder.size() || log_->encoder[next_].t_ns > now) return false;
  last_recorded_ = log_->encoder[next_++];
  have_recorded_ = true;
  out = last_recorded_;
  return true;
}

}  // namespace rotahrs::daemon
