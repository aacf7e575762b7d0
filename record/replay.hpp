#pragma once
// Offline replay of a daemon record log: the recorded inputs go through the
// same estimator_step() as live, in the recorded passes, as fast as the CPU
// allows; every output is compared bit for bit with the live one recorded
// next to it. `rotahrs replay` and the tests use this.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "estimator/navigator.hpp"
#include "record/log_reader.hpp"

namespace rotahrs::record {

// The daemon's recorder writes a StateChangeRecord with from = to = this code
// when its ring overflowed: records are missing, the replay cannot match.
inline constexpr std::uint16_t kRecorderLossCode = 0xFFFF;

struct ReplayMismatch {
  std::uint64_t index = 0;  // output number, from 0
  NavOutput live, replayed;
};

struct ReplayResult {
  std::uint64_t records = 0, imu_samples = 0, encoder_samples = 0, steps = 0, commands = 0, state_changes = 0;
  std::uint64_t nav_requests = 0;  // heading/installation changes applied between passes
  std::uint64_t live_outputs = 0, replayed_outputs = 0;
  std::uint64_t compared = 0, identical = 0, mismatches = 0;  // compared = identical + mismatches
  std::optional<ReplayMismatch> first_mismatch;
  std::uint64_t samples_outside_steps = 0;  // a log without step records (not from rotahrsd): fed as they come
  std::uint64_t recorder_losses = 0;        // the live recorder dropped records (see kRecorderLossCode)
  std::vector<LogIssue> issues;             // corruption met (file, byte offset); first LogReader::kMaxIssues
  std::uint64_t issue_count = 0;
  bool settings_from_log = false;
  std::int64_t first_t_ns = 0, last_t_ns = 0;  // span of the recorded samples
  // Everything matched and nothing was skipped or lost.
  bool clean() const {
    return issue_count == 0 && recorder_losses == 0 && mismatches == 0 && live_outputs == replayed_outputs &&
           compared == live_outputs;
  }
};

// live is nullptr when the log holds no live output for this replayed one.
using ReplayOutputFn = std::function<void(const NavOutput& replayed, const NavOutput* live)>;

// What a request changes in the navigator: the daemon's estimator thread
// applies it through this between two passes, and the replay at the same
// place. Returns why it was refused (nullptr: applied).
const char* apply_nav_request(Navigator& nav, const NavRequestRecord& q);

// settings: replay with these (from --config); nullopt: the log's own
// nav-settings record. Throws LogError when a sample comes before any
// settings are known.
ReplayResult replay_log(LogReader& reader, const std::optional<NavigatorSettings>& settings,
                        const ReplayOutputFn& on_output = {});

}  // namespace rotahrs::record
