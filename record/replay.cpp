#include "record/replay.hpp"

#include <deque>
#include <memory>

#include "estimator/estimator_step.hpp"
#include "record/log_writer.hpp"

namespace rotahrs::record {
namespace {

class Replayer {
 public:
  Replayer(const std::optional<NavigatorSettings>& settings, const ReplayOutputFn& on_output, ReplayResult& r)
      : on_output_(on_output), r_(r) {
    if (settings) nav_ = std::make_unique<Navigator>(*settings);
  }

  void on_record(const Record& rec) {
    ++r_.records;
    if (const auto* ns = std::get_if<NavSettingsRecord>(&rec)) {
      if (!nav_) {
        nav_ = std::make_unique<Navigator>(ns->settings);
        r_.settings_from_log = true;
      }
    } else if (const auto* step = std::get_if<EstimatorStepRecord>(&rec)) {
      flush();
      in_step_ = true;
      table_ = step->table;
      ++r_.steps;
    } else if (const auto* e = std::get_if<EncoderSample>(&rec)) {
      sample_seen(e->t_ns);
      encoders_.push_back(*e);
      ++r_.encoder_samples;
    } else if (const auto* s = std::get_if<ImuSample>(&rec)) {
      sample_seen(s->t_ns);
      imus_.push_back(*s);
      ++r_.imu_samples;
    } else if (const auto* out = std::get_if<NavOutput>(&rec)) {
      live_.push_back(*out);
      ++r_.live_outputs;
      match();
    } else if (const auto* sc = std::get_if<StateChangeRecord>(&rec)) {
      ++r_.state_changes;
      if (sc->from_state == kRecorderLossCode && sc->to_state == kRecorderLossCode) ++r_.recorder_losses;
    } else if (const auto* q = std::get_if<NavRequestRecord>(&rec)) {
      // The daemon applied it after the previous pass, before the next.
      flush();
      in_step_ = false;
      if (!nav_) throw LogError("nav-request before any nav-settings record: replay with --config FILE");
      apply_nav_request(*nav_, *q);
      ++r_.nav_requests;
    } else if (std::holds_alternative<CommandRecord>(rec)) {
      ++r_.commands;
    }
  }

  void finish() {
    flush();
    for (const NavOutput& o : replayed_)
      if (on_output_) on_output_(o, nullptr);
    replayed_.clear();
  }

 private:
  void sample_seen(std::int64_t t_ns) {
    if (!nav_) throw LogError("sample before any nav-settings record: replay with --config FILE");
    if (r_.imu_samples + r_.encoder_samples == 0) r_.first_t_ns = t_ns;
    r_.last_t_ns = t_ns;
    if (!in_step_) {
      ++r_.samples_outside_steps;
      // Not a rotahrsd log: feed sample by sample, the only order there is.
      in_step_ = true;
      flush();
      in_step_ = false;
    }
  }

  // Runs the pending pass through the same estimator_step() as the daemon.
  void flush() {
    if (!nav_ || !in_step_) return;
    std::size_t ie = 0, ii = 0;
    estimator_step(
        *nav_, table_, [&](EncoderSample& e) { return ie < encoders_.size() ? (e = encoders_[ie++], true) : false; },
        [&](ImuSample& s) { return ii < imus_.size() ? (s = imus_[ii++], true) : false; },
        [](const ImuSample&, bool) {},
        [&](const NavOutput& o) {
          replayed_.push_back(o);
          ++r_.replayed_outputs;
        });
    encoders_.clear();
    imus_.clear();
    match();
  }

  void match() {
    while (!live_.empty() && !replayed_.empty()) {
      const NavOutput& live = live_.front();
      const NavOutput& mine = replayed_.front();
      if (bitwise_equal(Record(live), Record(mine))) {
        ++r_.identical;
      } else {
        if (r_.mismatches == 0) r_.first_mismatch = ReplayMismatch{r_.compared, live, mine};
        ++r_.mismatches;
      }
      ++r_.compared;
      if (on_output_) on_output_(mine, &live);
      live_.pop_front();
      replayed_.pop_front();
    }
  }

  const ReplayOutputFn& on_output_;
  ReplayResult& r_;
  std::unique_ptr<Navigator> nav_;
  bool in_step_ = false;
  TableStatus table_;
  std::vector<EncoderSample> encoders_;
  std::vector<ImuSample> imus_;
  std::deque<NavOutput> live_, replayed_;
};

}  // namespace

const char* apply_nav_request(Navigator& nav, const NavRequestRecord& q) {
  switch (q.kind) {
    case NavRequestRecord::Kind::kSetHeading:
      nav.set_heading(q.heading_deg);
      return nullptr;
    case NavRequestRecord::Kind::kSetInstallation:
      nav.set_installation(from_row_major(q.C_b_r));
      return nullptr;
    case NavRequestRecord::Kind::kGyrocompass:
      return nav.start_gyrocompass();
  }
  return "unknown nav-request kind";
}

ReplayResult replay_log(LogReader& reader, const std::optional<NavigatorSettings>& settings,
                        const ReplayOutputFn& on_output) {
  ReplayResult r;
  Replayer rp(settings, on_output, r);
  while (const std::optional<Record> rec = reader.next()) rp.on_record(*rec);
  rp.finish();
  r.issues = reader.issues();
  r.issue_count = reader.issue_count();
  return r;
}

}  // namespace rotahrs::record
