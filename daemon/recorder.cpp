#include "daemon/recorder.hpp"

#include <pthread.h>

#include <chrono>
#include <ctime>

#include <spdlog/spdlog.h>

#include "record/log_writer.hpp"
#include "record/replay.hpp"

namespace rotahrs::daemon {
namespace {
constexpr auto kDrainPeriod = std::chrono::milliseconds(20);
constexpr auto kFlushPeriod = std::chrono::seconds(1);  // a crash loses at most this much
}  // namespace

std::filesystem::path recording_prefix(const RecordSettings& s, const std::string& state_dir) {
  const std::filesystem::path base =
      s.prefix.empty() ? std::filesystem::path(state_dir) / "rotahrsd" : std::filesystem::path(s.prefix);
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "-%Y%m%d-%H%M%S", &utc);
  std::filesystem::path p = base.string() + stamp;
  for (int n = 2; !record::log_files(p).empty(); ++n) p = base.string() + stamp + "-" + std::to_string(n);
  return p;
}

std::size_t Recorder::ring_element_bytes() { return sizeof(RtRecord); }

Recorder::Recorder(const RecordSettings& s, const std::filesystem::path& prefix, const NavigatorSettings& nav,
                   std::int64_t t0_ns)
    : prefix_(prefix), rt_ring_(static_cast<std::size_t>(s.ring_capacity)) {
  if (!prefix.parent_path().empty()) {
    std::error_code ec;
    std::filesystem::create_directories(prefix.parent_path(), ec);
    if (ec)
      throw record::LogError(prefix.parent_path().string() + ": cannot create the record directory: " + ec.message());
  }
  record::LogWriterSettings ws;
  ws.path_prefix = prefix;
  ws.max_file_bytes = static_cast<std::uint64_t>(s.max_file_bytes);
  writer_ = std::make_unique<record::LogWriter>(ws);
  write(record::NavSettingsRecord{t0_ns, nav});
  write(record::StateChangeRecord{t0_ns, 0, 0, "start"});
}

Recorder::~Recorder() { stop(); }

void Recorder::start() { thread_ = std::thread(&Recorder::run, this); }

void Recorder::stop() {
  if (thread_.joinable()) {
    stop_.store(true);
    thread_.join();
  }
  if (!writer_) return;
  drain();
  try {
    writer_->close();
  } catch (const record::LogError& e) {
    spdlog::error("recorder: {}", e.what());
    failed_.store(true);
  }
  writer_.reset();
  spdlog::info("recorder: {} records to {}.*.rlog, {} dropped (ring full)", written(), prefix_.string(), overflows());
}

void Recorder::run() {
  pthread_setname_np(pthread_self(), "rotahrs-rec");
  auto last_flush = std::chrono::steady_clock::now();
  for (auto next = last_flush; !stop_.load(); next += kDrainPeriod) {
    std::this_thread::sleep_until(next);
    drain();
    if (const auto now = std::chrono::steady_clock::now(); now - last_flush >= kFlushPeriod && !failed_.load()) {
      last_flush = now;
      try {
        writer_->flush();
      } catch (const record::LogError& e) {
        spdlog::error("recorder stopped: {}", e.what());
        failed_.store(true);
      }
    }
  }
}

void Recorder::push_event(record::Record r) {
  const std::lock_guard<std::mutex> lock(events_mutex_);
  events_.push_back(std::move(r));
}

void Recorder::drain() {
  for (RtRecord r; rt_ring_.pop(r);) {
    switch (r.type) {
      case record::RecordType::kImu:
        write(r.imu);
        break;
      case record::RecordType::kEncoder:
        write(r.encoder);
        break;
      case record::RecordType::kNavOutput:
        write(r.output);
        break;
      case record::RecordType::kEstimatorStep:
        write(r.step);
        break;
      case record::RecordType::kNavRequest:
        write(r.request);
        break;
      default:
        break;  // the real-time side pushes only these
    }
  }
  std::deque<record::Record> events;
  {
    const std::lock_guard<std::mutex> lock(events_mutex_);
    events.swap(events_);
  }
  for (const record::Record& r : events) write(r);
  // Losses go in the log, where the replay sees them.
  if (const std::uint64_t lost = overflows(); lost != overflows_marked_) {
    write(record::StateChangeRecord{
        last_t_ns_, record::kRecorderLossCode, record::kRecorderLossCode,
        "recorder ring full: " + std::to_string(lost - overflows_marked_) + " records dropped"});
    overflows_marked_ = lost;
  }
}

void Recorder::write(const record::Record& r) {
  if (failed_.load() || !writer_) return;
  try {
    writer_->write(r);
    last_t_ns_ = record::record_time_ns(r);
    written_.fetch_add(1, std::memory_order_relaxed);
  } catch (const record::LogError& e) {
    spdlog::error("recorder stopped: {}", e.what());  // disk full: the daemon runs on, unrecorded
    failed_.store(true);
  }
}

}  // namespace rotahrs::daemon
