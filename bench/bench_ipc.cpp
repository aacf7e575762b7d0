// Output path costs: snapshot publish/read (ns) and DDS publish-to-receive
// latency on loopback, in turn with Cyclone's own ddsperf ping-pong (same
// payload size), and DDS Security's cost. DDS always uses
// config/cyclonedds-loopback.xml.
//   bench_ipc [benchmark flags]          run everything; then the ratios
//   bench_ipc --pong                     (internal) the echo process
//   bench_ipc --command-pong DIR|-       (internal) the command echo, secure with DIR's commander identity
//   bench_ipc --attitude-reader XML      (internal) an attitude subscriber on Cyclone configuration XML
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <benchmark/benchmark.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ipc/dds.hpp"
#include "ipc/security.hpp"
#include "ipc/snapshot.hpp"
#include "tests/ipc/child_process.hpp"
#include "tests/ipc/pattern.hpp"
#include "tests/support/isolation.hpp"

namespace ipc = rotahrs::ipc;
using namespace std::chrono_literals;

namespace {

const std::string kSegment = "rotahrs_bench_" + std::to_string(getpid());
constexpr const char* kPongTopic = "rotahrs_bench/pong";

double g_dds_rtt_median_us = 0.0;          // filled by BM_DdsRoundTrip
double g_ddsperf_ratio = 0.0;              // ... with the median of its rounds' ratios to ddsperf
std::string g_security_dir;                // made by main (rotahrs security init) for the secure round trip
double g_command_rtt_median_us[2] = {};    // BM_DdsCommandRoundTrip, security off / on
double g_attitude_one_way_p50_us[2] = {};  // BM_DdsAttitudeOneWay, security off / on
double g_rotahrsd_cpu_pct[2] = {};         // BM_RotahrsdDds, security off / on

void BM_SnapshotPublish(benchmark::State& state) {
  ipc::SnapshotWriter writer({.name = kSegment, .mode = 0600, .group = {}});
  const ipc::Snapshot s = ipc::test::make_pattern(1);
  for (auto _ : state) {
    writer.publish(s);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_SnapshotPublish);

constexpr std::int64_t kNoHeartbeatStaleNs = 3'600'000'000'000;  // the writer here beats no heartbeat

// One read of Out (the whole snapshot, or issue 15's core words: time,
// attitude, rates, state, flags) by `read`, no writer running.
template <class Out, class Read>
void snapshot_read(benchmark::State& state, Read&& read) {
  ipc::SnapshotWriter writer({.name = kSegment, .mode = 0600, .group = {}});
  writer.publish(ipc::test::make_pattern(1));
  Out out{};
  for (auto _ : state) {
    if (read(out) != ipc::ReadResult::kOk) state.SkipWithError("read failed");
    benchmark::DoNotOptimize(out);
  }
}
template <class Out>
void snapshot_read(benchmark::State& state) {
  ipc::SnapshotReader reader({.name = kSegment, .stale_after_ns = kNoHeartbeatStaleNs});
  snapshot_read<Out>(state, [&](Out& out) { return reader.read(out); });
}
void BM_SnapshotRead(benchmark::State& state) { snapshot_read<ipc::Snapshot>(state); }
BENCHMARK(BM_SnapshotRead);
void BM_SnapshotReadCore(benchmark::State& state) { snapshot_read<ipc::SnapshotCore>(state); }
BENCHMARK(BM_SnapshotReadCore);

// The core read through the C API, as a C or FFI consumer makes it.
void BM_SnapshotReadCoreCApi(benchmark::State& state) {
  const std::unique_ptr<rotahrs_reader, void (*)(rotahrs_reader*)> reader(
      rotahrs_reader_create(kSegment.c_str(), kNoHeartbeatStaleNs, 0), rotahrs_reader_destroy);
  if (!reader) {
    state.SkipWithError("rotahrs_reader_create failed");
    return;
  }
  snapshot_read<rotahrs_snapshot_core>(state, [&](rotahrs_snapshot_core& out) {
    return static_cast<ipc::ReadResult>(rotahrs_reader_read_core(reader.get(), &out, nullptr));
  });
}
BENCHMARK(BM_SnapshotReadCoreCApi);

// A read of Out while another thread publishes every `period` (0: flat
// out): the cost with retries.
template <class Out>
void snapshot_read_under_writer(benchmark::State& state, std::chrono::microseconds period) {
  ipc::SnapshotWriter writer({.name = kSegment, .mode = 0600, .group = {}});
  writer.publish(ipc::test::make_pattern(1));
  std::atomic<bool> stop{false};
  std::thread writer_thread([&] {
    std::uint64_t i = 2;
    for (auto next = std::chrono::steady_clock::now(); !stop.load(std::memory_order_relaxed);) {
      if (period.count() > 0) std::this_thread::sleep_until(next += period);
      writer.publish(ipc::test::make_pattern(i++));
    }
  });
  ipc::SnapshotReader reader({.name = kSegment});
  Out out{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(reader.read(out));
    benchmark::DoNotOptimize(out);
  }
  stop = true;
  writer_thread.join();
  state.counters["retries_per_read"] =
      benchmark::Counter(static_cast<double>(reader.retries()) / static_cast<double>(state.iterations()));
}
// The core words with a writer at 2 kHz (the fastest IMU rate the daemon runs) on the other core.
void BM_SnapshotReadCoreUnder2kHzWriter(benchmark::State& state) {
  snapshot_read_under_writer<ipc::SnapshotCore>(state, 500us);
}
BENCHMARK(BM_SnapshotReadCoreUnder2kHzWriter);
void BM_SnapshotReadUnderWriter(benchmark::State& state) { snapshot_read_under_writer<ipc::Snapshot>(state, 0us); }
BENCHMARK(BM_SnapshotReadUnderWriter);

// Round trip, structured like ddsperf's ping-pong so the two compare like
// with like: listeners on both sides, the next attitude is published from
// the listener that received the echo (no application-thread wake-up in the
// loop). Publish-to-receive latency is half the round trip, as ddsperf reports.
struct Ping {
  ipc::DdsPublisher* publisher = nullptr;
  ipc::Snapshot snapshot{};
  std::uint64_t last = 0;
  std::chrono::steady_clock::time_point sent;
  std::vector<double> rtt_us;
  std::atomic<bool> done{false};
  std::atomic<bool> failed{false};
};

// The echo of the attitude last sent came back: record, send the next one.
// Sample is the echo's type, Key the field that carries the output_count.
template <typename Sample, auto Key>
void on_echo(dds_entity_t reader, void* arg) {
  auto& ping = *static_cast<Ping*>(arg);
  Sample back{};
  void* samples[1] = {&back};
  dds_sample_info_t info{};
  while (dds_take(reader, samples, &info, 1, 1) == 1) {
    if (!info.valid_data || back.*Key != ping.snapshot.output_count || ping.done) continue;
    const auto now = std::chrono::steady_clock::now();
    ping.rtt_us.push_back(std::chrono::duration<double, std::micro>(now - ping.sent).count());
    if (ping.snapshot.output_count == ping.last) {
      ping.done = true;
      return;
    }
    ++ping.snapshot.output_count;
    ping.sent = std::chrono::steady_clock::now();
    try {
      ping.publisher->publish_attitude(ping.snapshot);
    } catch (const ipc::DdsError&) {
      ping.failed = true;
      ping.done = true;
    }
  }
}

// Sends the first attitude and waits (bounded) for the listener to finish the chain.
void run_round_trips(Ping& ping, ipc::DdsPublisher& publisher, std::uint64_t round_trips) {
  ping.last = ping.snapshot.output_count + round_trips;
  ++ping.snapshot.output_count;
  ping.sent = std::chrono::steady_clock::now();
  publisher.publish_attitude(ping.snapshot);
  const auto end = std::chrono::steady_clock::now() + 60s;
  while (!ping.done && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(1ms);
}

// The benchmark's counters from the round trips; the median round trip, us.
double report_round_trips(benchmark::State& state, Ping& ping) {
  std::sort(ping.rtt_us.begin(), ping.rtt_us.end());
  const double median = ping.rtt_us[ping.rtt_us.size() / 2];
  state.counters["round_trips"] = static_cast<double>(ping.rtt_us.size());
  state.counters["rtt_median_us"] = median;
  state.counters["rtt_p99_us"] = ping.rtt_us[ping.rtt_us.size() * 99 / 100];
  state.counters["one_way_median_us"] = median / 2;
  return median;
}

// A reader or writer on the echo topic, with the attitude QoS.
dds_entity_t echo_endpoint(ipc::DdsNode& node, bool writer, dds_listener_t* listener) {
  dds_qos_t* qos = ipc::topic_qos(ipc::Topic::kAttitude);
  const dds_entity_t topic = dds_create_topic(node.participant(), &rotahrs_dds_Attitude_desc, kPongTopic, qos, nullptr);
  dds_entity_t e = topic;
  if (topic > 0) {
    e = writer ? dds_create_writer(node.participant(), topic, qos, listener)
               : dds_create_reader(node.participant(), topic, qos, listener);
  }
  dds_delete_qos(qos);
  return e;
}

double ddsperf_one_way_median_us(int seconds);

// Ours and ddsperf's in turn, kRounds times, so that both see the same
// machine load; the ratio is the median of the rounds' ratios.
void BM_DdsRoundTrip(benchmark::State& state) {
  constexpr int kRounds = 5, kDdsperfSeconds = 2;
  constexpr std::uint64_t kRoundTrips = 4'000;  // per round: about as long as ddsperf's

  rotahrs::ipc::test::ChildProcess pong({"/proc/self/exe", "--pong"});
  if (pong.read_line(20s) != "ready") {
    state.SkipWithError("pong process did not start");
    return;
  }
  ipc::DdsNode node;
  ipc::DdsPublisher publisher(node, false);
  Ping ping;
  ping.publisher = &publisher;
  ping.snapshot = ipc::test::make_pattern(1);
  ping.snapshot.state = ROTAHRS_STATE_RUNNING;  // the pattern's words are no valid enumerators
  ping.snapshot.source = ROTAHRS_SOURCE_SIM;
  ping.rtt_us.reserve(kRoundTrips);
  dds_listener_t* listener = dds_create_listener(&ping);
  dds_lset_data_available(listener, on_echo<rotahrs_dds_Attitude, &rotahrs_dds_Attitude::output_count>);
  const dds_entity_t reader = echo_endpoint(node, false, listener);
  dds_delete_listener(listener);
  if (reader < 0 || !ipc::wait_for_readers(publisher.writer(ipc::Topic::kAttitude), 1, DDS_SECS(20))) {
    state.SkipWithError("DDS setup failed or pong never matched");
    return;
  }
  dds_sleepfor(DDS_MSECS(300));  // let the return path match too
  std::vector<double> ratios;
  bool complete = true;
  for (auto _ : state) {
    for (int round = 0; round < kRounds && complete; ++round) {
      const std::size_t first = ping.rtt_us.size();
      ping.done = false;
      run_round_trips(ping, publisher, kRoundTrips);
      complete = ping.done && !ping.failed && ping.rtt_us.size() > first;
      if (!complete) break;
      std::vector<double> this_round(ping.rtt_us.begin() + static_cast<std::ptrdiff_t>(first), ping.rtt_us.end());
      std::sort(this_round.begin(), this_round.end());
      const double ours_us = this_round[this_round.size() / 2] / 2;
      const double ddsperf_us = ddsperf_one_way_median_us(kDdsperfSeconds);
      std::printf("round %d: rotahrs attitude %.1f us, ddsperf %.1f us (one way, medians)\n", round + 1, ours_us,
                  ddsperf_us);
      if (ddsperf_us > 0.0) ratios.push_back(ours_us / ddsperf_us);
    }
  }
  dds_delete(reader);  // stops the listener before `ping` goes out of scope
  pong.kill_hard();
  pong.wait_exit();
  if (!complete || ping.rtt_us.empty()) {
    state.SkipWithError("round trips did not complete");
    return;
  }
  if (ratios.empty()) {
    state.SkipWithError("no figures from ddsperf (is cyclonedds-tools installed?)");
    return;
  }
  g_dds_rtt_median_us = report_round_trips(state, ping);
  std::sort(ratios.begin(), ratios.end());
  g_ddsperf_ratio = ratios[ratios.size() / 2];
  state.counters["ratio_to_ddsperf"] = g_ddsperf_ratio;
}
BENCHMARK(BM_DdsRoundTrip)->Iterations(1)->Unit(benchmark::kMillisecond);

// The echo side: every attitude straight back, from the listener.
void on_attitude(dds_entity_t reader, void* arg) {
  const dds_entity_t out = *static_cast<dds_entity_t*>(arg);
  rotahrs_dds_Attitude a{};
  void* samples[1] = {&a};
  dds_sample_info_t info{};
  while (dds_take(reader, samples, &info, 1, 1) == 1) {
    if (info.valid_data && dds_write(out, &a) < 0) std::_Exit(1);
  }
}

// An echo process: every attitude `node` receives goes to `echo` (writer
// `out`, kept alive by the caller) from the listener; "ready" once set up.
int serve_echo(const char* what, ipc::DdsNode& node, dds_entity_t& out, dds_on_data_available_fn echo) {
  if (out < 0) {
    std::fprintf(stderr, "%s: %s\n", what, dds_strretcode(out));
    return 1;
  }
  dds_listener_t* listener = dds_create_listener(&out);
  dds_lset_data_available(listener, echo);
  dds_qos_t* qos = ipc::topic_qos(ipc::Topic::kAttitude);
  const dds_entity_t in = dds_create_reader(node.participant(), node.topic(ipc::Topic::kAttitude), qos, listener);
  dds_delete_qos(qos);
  dds_delete_listener(listener);
  if (in < 0) {
    std::fprintf(stderr, "%s: %s\n", what, dds_strretcode(in));
    return 1;
  }
  std::printf("ready\n");
  std::fflush(stdout);
  std::this_thread::sleep_for(120s);  // killed by the benchmark; the cap bounds a stuck run
  return 0;
}

int run_pong() {
  ipc::DdsNode node;
  static dds_entity_t out = echo_endpoint(node, true, nullptr);
  return serve_echo("pong", node, out, on_attitude);
}

// Issue 18: DDS Security's cost, off and on in the same run, over the
// topics the roles grant: the daemon's identity publishes the attitude
// (signed when on), a commander identity echoes each one as a Command whose
// request_id is the attitude's output_count (encrypted when on). Listeners
// on both sides, as above (the same Ping); one way is half the round trip.

// Domain 0 is the loopback config's default; secure nodes get their own instance of it.
ipc::DdsSettings bench_settings(const std::string& security_dir, const char* identity) {
  ipc::DdsSettings s;
  if (!security_dir.empty()) {
    s.domain_id = 0;
    s.config_xml = ipc::security::cyclone_config(security_dir, identity);
  }
  return s;
}

void BM_DdsCommandRoundTrip(benchmark::State& state) {
  constexpr std::uint64_t kRoundTrips = 10'000;
  const bool secure = state.range(0) != 0;
  state.SetLabel(secure ? "security on" : "security off");
  if (secure && g_security_dir.empty()) {
    state.SkipWithError("no security directory");
    return;
  }
  const std::string dir = secure ? g_security_dir : "";
  rotahrs::ipc::test::ChildProcess pong({"/proc/self/exe", "--command-pong", secure ? dir : "-"});
  if (pong.read_line(20s) != "ready") {
    state.SkipWithError("command pong process did not start");
    return;
  }
  ipc::DdsNode node(bench_settings(dir, "daemon"));
  ipc::DdsPublisher publisher(node, false);
  Ping ping;
  ping.publisher = &publisher;
  ping.snapshot = ipc::test::make_pattern(1);
  ping.snapshot.state = ROTAHRS_STATE_RUNNING;  // the pattern's words are no valid enumerators
  ping.snapshot.source = ROTAHRS_SOURCE_SIM;
  ping.rtt_us.reserve(kRoundTrips + 1);
  dds_listener_t* listener = dds_create_listener(&ping);
  dds_lset_data_available(listener, on_echo<rotahrs_dds_Command, &rotahrs_dds_Command::request_id>);
  dds_qos_t* qos = ipc::topic_qos(ipc::Topic::kCommand);
  const dds_entity_t reader = dds_create_reader(node.participant(), node.topic(ipc::Topic::kCommand), qos, listener);
  dds_delete_qos(qos);
  dds_delete_listener(listener);
  bool matched = reader > 0 && ipc::wait_for_readers(publisher.writer(ipc::Topic::kAttitude), 1, DDS_SECS(20));
  for (int i = 0; matched && i < 2000; ++i) {  // the return path: the pong's command writer
    dds_subscription_matched_status_t st{};
    dds_get_subscription_matched_status(reader, &st);
    if (st.current_count > 0) break;
    if (i == 1999) matched = false;
    dds_sleepfor(DDS_MSECS(10));
  }
  if (!matched) {
    if (reader > 0) dds_delete(reader);
    state.SkipWithError("DDS setup failed or the command pong never matched");
    return;
  }
  dds_sleepfor(DDS_MSECS(300));
  for (auto _ : state) run_round_trips(ping, publisher, kRoundTrips);
  dds_delete(reader);
  pong.kill_hard();
  pong.wait_exit();
  if (!ping.done || ping.failed || ping.rtt_us.empty()) {
    state.SkipWithError("round trips did not complete");
    return;
  }
  g_command_rtt_median_us[secure ? 1 : 0] = report_round_trips(state, ping);
}
BENCHMARK(BM_DdsCommandRoundTrip)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

// The command echo: each attitude back as a Command (request_id = output_count).
void on_attitude_to_command(dds_entity_t reader, void* arg) {
  const dds_entity_t out = *static_cast<dds_entity_t*>(arg);
  rotahrs_dds_Attitude a{};
  void* samples[1] = {&a};
  dds_sample_info_t info{};
  while (dds_take(reader, samples, &info, 1, 1) == 1) {
    if (!info.valid_data) continue;
    rotahrs_dds_Command c{};
    std::strncpy(c.client_id, "bench", sizeof c.client_id - 1);
    c.request_id = a.output_count;
    c.kind = rotahrs_dds_CMD_PARK;
    if (dds_write(out, &c) < 0) std::_Exit(1);
  }
}

int run_command_pong(const std::string& dir) {
  ipc::DdsNode node(bench_settings(dir == "-" ? "" : dir, "commander"));
  dds_qos_t* qos = ipc::topic_qos(ipc::Topic::kCommand);
  static dds_entity_t out = dds_create_writer(node.participant(), node.topic(ipc::Topic::kCommand), qos, nullptr);
  dds_delete_qos(qos);
  return serve_echo("command pong", node, out, on_attitude_to_command);
}

// Issue 18: what security costs the attitude itself, publish -> receive
// one way (CLOCK_MONOTONIC is one clock for both processes, so no round
// trip is needed), and what it costs rotahrsd. Both run off and on in turn
// on a wire domain claimed like the tests' (tests/support/isolation.hpp),
// so a rotahrsd live on domain 0 neither receives the bench's attitudes nor
// sends it its own. The subscriber is a reader-role identity when secure,
// as a vehicle's client would be.

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::filesystem::path g_bench_dir;  // made by main: the security directory, configurations, state
int g_wire_domain = -1;             // claimed by main

// A Cyclone configuration file for IDENTITY (the plain loopback one when not
// secure) on the claimed wire domain.
std::string config_file(bool secure, const std::string& identity) {
  const std::string xml = secure ? ipc::security::cyclone_config(g_security_dir, identity, g_wire_domain)
                                 : ipc::security::loopback_config(g_wire_domain);
  const std::filesystem::path path = g_bench_dir / (identity + (secure ? "-secure.xml" : "-plain.xml"));
  std::ofstream(path) << xml;
  return path.string();
}

// Its own domain instance on the file's configuration (wire domain from its ExternalDomainId).
ipc::DdsSettings settings_from_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  ipc::DdsSettings s;
  s.domain_id = 0;
  s.config_xml = text.str();
  return s;
}

struct Latencies {
  std::vector<double> one_way_us;  // receive time - the sample's t_ns
  std::atomic<bool> overflow{false};
};

void on_attitude_received(dds_entity_t reader, void* arg) {
  auto& lat = *static_cast<Latencies*>(arg);
  rotahrs_dds_Attitude a{};
  void* samples[1] = {&a};
  dds_sample_info_t info{};
  while (dds_take(reader, samples, &info, 1, 1) == 1) {
    const std::int64_t now = monotonic_ns();
    if (!info.valid_data) continue;
    if (lat.one_way_us.size() == lat.one_way_us.capacity()) {
      lat.overflow = true;  // never reallocates under the listener
      continue;
    }
    lat.one_way_us.push_back(static_cast<double>(now - a.t_ns) * 1e-3);
  }
}

// The subscriber process: "ready" once its reader exists, then every
// attitude's receive time - t_ns until SIGTERM (capped at 300 s); then
// "received N p50 P50 p99 P99" (us) on stdout.
int run_attitude_reader(const std::string& config_path) {
  sigset_t term;
  sigemptyset(&term);
  sigaddset(&term, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &term, nullptr);  // before Cyclone's threads, which inherit it
  Latencies lat;
  lat.one_way_us.reserve(1'000'000);
  try {
    ipc::DdsNode node(settings_from_file(config_path));
    dds_listener_t* listener = dds_create_listener(&lat);
    dds_lset_data_available(listener, on_attitude_received);
    dds_qos_t* qos = ipc::topic_qos(ipc::Topic::kAttitude);
    const dds_entity_t reader = dds_create_reader(node.participant(), node.topic(ipc::Topic::kAttitude), qos, listener);
    dds_delete_qos(qos);
    dds_delete_listener(listener);
    if (reader < 0) {
      std::fprintf(stderr, "attitude reader: %s\n", dds_strretcode(reader));
      return 1;
    }
    std::printf("ready\n");
    std::fflush(stdout);
    const timespec cap{300, 0};
    sigtimedwait(&term, nullptr, &cap);
    dds_delete(reader);  // no listener call after this
  } catch (const ipc::DdsError& e) {
    std::fprintf(stderr, "attitude reader: %s\n", e.what());
    return 1;
  }
  std::vector<double>& v = lat.one_way_us;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    return v.empty() ? -1.0 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  std::printf("received %zu p50 %.1f p99 %.1f%s\n", v.size(), at(0.5), at(0.99), lat.overflow ? " overflow" : "");
  return 0;
}

// The reader's figures: {samples, p50 us, p99 us}, or samples -1 when it gave none.
struct ReaderFigures {
  double samples = -1.0, p50_us = 0.0, p99_us = 0.0;
};
ReaderFigures stop_reader(rotahrs::ipc::test::ChildProcess& reader) {
  kill(reader.pid(), SIGTERM);
  ReaderFigures f;
  if (const auto line = reader.read_line(20s)) {
    if (std::sscanf(line->c_str(), "received %lf p50 %lf p99 %lf", &f.samples, &f.p50_us, &f.p99_us) != 3)
      f.samples = -1.0;
  }
  reader.wait_exit();
  return f;
}

// The attitude at the daemon's top rate (200 Hz), published by the daemon's
// identity, t_ns stamped just before dds_write.
void BM_DdsAttitudeOneWay(benchmark::State& state) {
  constexpr int kRateHz = 200, kSamples = 4000;
  const bool secure = state.range(0) != 0;
  state.SetLabel(secure ? "security on" : "security off");
  if (g_bench_dir.empty() || (secure && g_security_dir.empty())) {
    state.SkipWithError("no bench or security directory");
    return;
  }
  rotahrs::ipc::test::ChildProcess reader({"/proc/self/exe", "--attitude-reader", config_file(secure, "reader")});
  if (reader.read_line(20s) != "ready") {
    state.SkipWithError("attitude reader did not start");
    return;
  }
  ipc::DdsNode node(settings_from_file(config_file(secure, "daemon")));
  ipc::DdsPublisher publisher(node, false);
  if (!ipc::wait_for_readers(publisher.writer(ipc::Topic::kAttitude), 1, DDS_SECS(20))) {
    state.SkipWithError("the attitude reader never matched");
    return;
  }
  dds_sleepfor(DDS_MSECS(300));  // past the handshake's aftermath
  ipc::Snapshot snapshot = ipc::test::make_pattern(1);
  snapshot.state = ROTAHRS_STATE_RUNNING;  // the pattern's words are no valid enumerators
  snapshot.source = ROTAHRS_SOURCE_SIM;
  for (auto _ : state) {
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < kSamples; ++i) {
      next += std::chrono::microseconds(1'000'000 / kRateHz);
      std::this_thread::sleep_until(next);
      ++snapshot.output_count;
      snapshot.t_ns = monotonic_ns();
      publisher.publish_attitude(snapshot);
    }
  }
  dds_sleepfor(DDS_MSECS(200));  // the last ones in flight
  const ReaderFigures f = stop_reader(reader);
  if (f.samples < 0.9 * kSamples) {
    state.SkipWithError("the reader received too few attitudes");
    return;
  }
  state.counters["received"] = f.samples;
  state.counters["one_way_p50_us"] = f.p50_us;
  state.counters["one_way_p99_us"] = f.p99_us;
  g_attitude_one_way_p50_us[secure ? 1 : 0] = f.p50_us;
}
BENCHMARK(BM_DdsAttitudeOneWay)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

// rotahrsd itself on the simulated rig, IMU and attitude at 200 Hz, one
// subscriber: its CPU from --bench, and the subscriber's IMU stamp ->
// received latency (the whole path: estimator, publisher thread, DDS).
void BM_RotahrsdDds(benchmark::State& state) {
  constexpr double kRunS = 20.0;
  const bool secure = state.range(0) != 0;
  state.SetLabel(secure ? "security on" : "security off");
  if (g_bench_dir.empty() || (secure && g_security_dir.empty())) {
    state.SkipWithError("no bench or security directory");
    return;
  }
  const std::filesystem::path toml = g_bench_dir / (secure ? "rotahrsd-secure.toml" : "rotahrsd-plain.toml");
  std::ofstream(toml) << "[daemon]\nstate_dir = \"" << (g_bench_dir / "state").string() << "\"\n"
                      << "log_level = \"warn\"\nlock_memory = false\n"
                      << "[imu]\nrate_hz = 200\n"
                      << "[outputs]\nshm_name = \"\"\ndds_config = \"" << config_file(secure, "daemon") << "\"\n"
                      << "attitude_rate_hz = 200\n";
  rotahrs::ipc::test::ChildProcess reader({"/proc/self/exe", "--attitude-reader", config_file(secure, "reader")});
  if (reader.read_line(20s) != "ready") {
    state.SkipWithError("attitude reader did not start");
    return;
  }
  double cpu_pct = -1.0;
  for (auto _ : state) {
    rotahrs::ipc::test::ChildProcess daemon(
        {ROTAHRSD_PATH, "--config", toml.string(), "--run-for", std::to_string(kRunS), "--bench"});
    while (const auto line = daemon.read_line(std::chrono::seconds(static_cast<int>(kRunS) + 30))) {
      std::sscanf(line->c_str(), "bench: CPU %lf", &cpu_pct);
    }
    if (daemon.wait_exit() != 0) cpu_pct = -1.0;
  }
  const ReaderFigures f = stop_reader(reader);
  if (cpu_pct < 0.0 || f.samples < 100.0 * kRunS) {
    state.SkipWithError("rotahrsd failed or the reader received too few attitudes");
    return;
  }
  state.counters["cpu_pct"] = cpu_pct;
  state.counters["received"] = f.samples;
  state.counters["stamp_to_rx_p50_us"] = f.p50_us;
  state.counters["stamp_to_rx_p99_us"] = f.p99_us;
  g_rotahrsd_cpu_pct[secure ? 1 : 0] = cpu_pct;
}
BENCHMARK(BM_RotahrsdDds)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// Cyclone's ddsperf ping-pong on the same loopback config, with our
// attitude's payload size: median of its per-second "50%" figures. ddsperf
// reports half the round trip (its update_roundtrip records (tnow - tsent) /
// 2), i.e. one-way latency.
double ddsperf_one_way_median_us(int seconds) {
  const std::string duration = std::to_string(seconds), size = std::to_string(sizeof(rotahrs_dds_Attitude));
  rotahrs::ipc::test::ChildProcess pong({"/usr/bin/ddsperf", "-D", duration, "pong"});
  rotahrs::ipc::test::ChildProcess ping({"/usr/bin/ddsperf", "-D", duration, "ping", "size", size});
  std::vector<double> medians;
  while (auto line = ping.read_line(std::chrono::seconds(seconds + 10))) {
    const auto at = line->find(" 50% ");
    if (at != std::string::npos) medians.push_back(std::strtod(line->c_str() + at + 5, nullptr));
  }
  ping.wait_exit();
  pong.wait_exit();
  if (medians.empty()) return 0.0;
  std::sort(medians.begin(), medians.end());
  return medians[medians.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  // 1. Loopback only, whatever the caller's environment says.
  setenv("CYCLONEDDS_URI", "file://" ROTAHRS_LOOPBACK_CONFIG, 1);
  if (argc == 2 && std::strcmp(argv[1], "--pong") == 0) return run_pong();
  if (argc == 3 && std::strcmp(argv[1], "--command-pong") == 0) return run_command_pong(argv[2]);
  if (argc == 3 && std::strcmp(argv[1], "--attitude-reader") == 0) return run_attitude_reader(argv[2]);
  const rotahrs::test::DdsDomain wire_domain;
  g_wire_domain = wire_domain.id();
  {
    char dir[] = "/tmp/rotahrs-bench-security-XXXXXX";
    if (mkdtemp(dir) != nullptr) {
      g_bench_dir = dir;
      ipc::security::InitOptions o;
      o.dir = g_bench_dir / "sec";
      ipc::security::init(o);
      g_security_dir = o.dir;
    }
  }

  // 2. Our benchmarks.
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  ipc::SnapshotWriter::remove(kSegment);

  // 3. The ratio of one-way latencies to ddsperf's, measured in turn (target: within 1.5x).
  if (g_ddsperf_ratio > 0.0) {
    std::printf(
        "\nDDS publish-to-receive (half round trip), loopback, median: rotahrs attitude %.1f us; against "
        "ddsperf ping-pong (%zu-byte payload) round by round, median ratio %.2f (target <= 1.5)\n",
        g_dds_rtt_median_us / 2, sizeof(rotahrs_dds_Attitude), g_ddsperf_ratio);
  }
  if (g_command_rtt_median_us[0] > 0.0 && g_command_rtt_median_us[1] > 0.0) {
    std::printf("DDS attitude -> command round trip, one way, median: security off %.1f us, on %.1f us (x%.2f)\n",
                g_command_rtt_median_us[0] / 2, g_command_rtt_median_us[1] / 2,
                g_command_rtt_median_us[1] / g_command_rtt_median_us[0]);
  }
  if (g_attitude_one_way_p50_us[0] > 0.0 && g_attitude_one_way_p50_us[1] > 0.0) {
    std::printf(
        "DDS attitude publish -> receive at 200 Hz, one way, median: security off %.1f us, on %.1f us (x%.2f)\n",
        g_attitude_one_way_p50_us[0], g_attitude_one_way_p50_us[1],
        g_attitude_one_way_p50_us[1] / g_attitude_one_way_p50_us[0]);
  }
  if (g_rotahrsd_cpu_pct[0] > 0.0 && g_rotahrsd_cpu_pct[1] > 0.0) {
    std::printf(
        "rotahrsd at 200 Hz, attitude on DDS at 200 Hz: CPU security off %.2f %%, on %.2f %% of one core (x%.2f)\n",
        g_rotahrsd_cpu_pct[0], g_rotahrsd_cpu_pct[1], g_rotahrsd_cpu_pct[1] / g_rotahrsd_cpu_pct[0]);
  }
  if (!g_bench_dir.empty()) std::filesystem::remove_all(g_bench_dir);
  return 0;
}
