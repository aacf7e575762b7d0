// Shared-memory snapshot: consistency under a flat-out writer, liveness after
// SIGKILL, re-attachment, permissions, version checks. Every test uses its
// own segment name (PID + test name) and removes it.
#include <fcntl.h>
#include <grp.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <atomic>
#include <bit>
#include <boost/interprocess/mapped_region.hpp>
#include <boost/interprocess/shared_memory_object.hpp>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <thread>
#include <vector>

#include "ipc/snapshot.hpp"
#include "tests/ipc/child_process.hpp"
#include "tests/ipc/deadline.hpp"
#include "tests/ipc/pattern.hpp"

namespace rotahrs::ipc {
namespace {

using namespace std::chrono_literals;
using test::check_pattern;
using test::ChildProcess;
using test::Deadline;
using test::make_pattern;
using Clock = std::chrono::steady_clock;

// Unique per process and test; removed on scope exit whatever happens.
class SegmentName {
 public:
  SegmentName() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    name_ = "rotahrs_test_" + std::to_string(getpid()) + "_" + info->name();
  }
  ~SegmentName() { boost::interprocess::shared_memory_object::remove(name_.c_str()); }
  const std::string& str() const { return name_; }
  operator const std::string&() const { return name_; }

 private:
  std::string name_;
};

struct stat stat_segment(const std::string& name) {
  struct stat st {};
  const std::string path = "/dev/shm/" + name;  // where glibc's shm_open keeps names
  EXPECT_EQ(stat(path.c_str(), &st), 0) << path;
  return st;
}

std::string shm_path(const std::string& name) { return "/dev/shm/" + name; }

// A segment made by hand, header words as given, no writer lock unless taken.
class RawSegment {
 public:
  RawSegment(const std::string& name, std::uint64_t magic, std::uint64_t version, std::uint64_t segment_size,
             std::uint64_t snapshot_size) {
    namespace bip = boost::interprocess;
    bip::shared_memory_object::remove(name.c_str());
    shm_ = bip::shared_memory_object(bip::create_only, name.c_str(), bip::read_write, bip::permissions(0600));
    shm_.truncate(static_cast<bip::offset_t>(segment_size));
    region_ = bip::mapped_region(shm_, bip::read_write);
    words_ = static_cast<std::uint64_t*>(region_.get_address());
    words_[ROTAHRS_SHM_OFF_MAGIC / 8] = magic;
    words_[ROTAHRS_SHM_OFF_LAYOUT_VERSION / 8] = version;
    words_[ROTAHRS_SHM_OFF_SEGMENT_SIZE / 8] = segment_size;
    words_[ROTAHRS_SHM_OFF_SNAPSHOT_SIZE / 8] = snapshot_size;
  }
  // A current-layout segment with one snapshot published (seq 2) and this heartbeat.
  RawSegment(const std::string& name, std::int64_t heartbeat_ns)
      : RawSegment(name, ROTAHRS_SHM_MAGIC, ROTAHRS_SHM_LAYOUT_VERSION, ROTAHRS_SHM_SEGMENT_SIZE, sizeof(Snapshot)) {
    words_[ROTAHRS_SHM_OFF_HEARTBEAT / 8] = static_cast<std::uint64_t>(heartbeat_ns);
    words_[ROTAHRS_SHM_OFF_SEQ / 8] = 2;
  }
  int fd() const { return shm_.get_mapping_handle().handle; }

 private:
  boost::interprocess::shared_memory_object shm_;
  boost::interprocess::mapped_region region_;
  std::uint64_t* words_ = nullptr;
};

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

// argv that runs the snapshot peer as another user (nobody) when we are
// root, so that file permissions apply to it; as ourselves otherwise.
std::vector<std::string> peer_as_other_user(std::vector<std::string> args) {
  args.insert(args.begin(), ROTAHRS_SNAPSHOT_PEER);
  if (geteuid() == 0)
    args.insert(args.begin(), {"/usr/bin/setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"});
  return args;
}

// All lines the child prints (it exits by itself).
std::string all_output(ChildProcess& child) {
  std::string out;
  while (const auto line = child.read_line(10s)) out += *line + "\n";
  child.wait_exit();
  return out;
}

// Reads until `want` or until the deadline; returns the last result.
ReadResult read_until(SnapshotReader& reader, ReadResult want, std::chrono::seconds cap, Snapshot& s,
                      WriterInfo* info = nullptr) {
  const auto end = Clock::now() + cap;
  ReadResult r = reader.read(s, info);
  while (r != want && Clock::now() < end) {
    std::this_thread::sleep_for(1ms);
    r = reader.read(s, info);
  }
  return r;
}

TEST(Snapshot, ReaderGetsExactlyWhatWasPublished) {
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  SnapshotReader reader({.name = name});
  Snapshot s{};
  EXPECT_EQ(reader.read(s), ReadResult::kStale) << "nothing published yet";

  const Snapshot sent = make_pattern(42);
  writer.publish(sent);
  WriterInfo info{};
  ASSERT_EQ(reader.read(s, &info), ReadResult::kOk);
  EXPECT_EQ(std::bit_cast<test::Words>(s), std::bit_cast<test::Words>(sent));
  EXPECT_EQ(info.writer_pid, static_cast<std::uint64_t>(getpid()));
  EXPECT_EQ(info.generation, 1U);
  EXPECT_GE(info.heartbeat_age_ns, 0);
}

// The core read (issue 15) takes the snapshot's words 0-11, state and status_flags.
static bool core_matches(const SnapshotCore& c, const Snapshot& s) {
  return c.t_ns == s.t_ns && c.output_count == s.output_count && std::memcmp(c.q_d_n, s.q_d_n, sizeof c.q_d_n) == 0 &&
         std::bit_cast<std::uint64_t>(c.pitch_rad) == std::bit_cast<std::uint64_t>(s.pitch_rad) &&
         std::bit_cast<std::uint64_t>(c.roll_rad) == std::bit_cast<std::uint64_t>(s.roll_rad) &&
         std::bit_cast<std::uint64_t>(c.heading_rad) == std::bit_cast<std::uint64_t>(s.heading_rad) &&
         std::memcmp(c.w_nd_d_rad_s, s.w_nd_d_rad_s, sizeof c.w_nd_d_rad_s) == 0 && c.state == s.state &&
         c.status_flags == s.status_flags;
}

TEST(Snapshot, TheCoreReadGetsThoseWordsOfWhatWasPublished) {
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  SnapshotReader reader({.name = name});
  SnapshotCore c{};
  EXPECT_EQ(reader.read(c), ReadResult::kStale) << "nothing published yet";
  for (const std::uint64_t i : {42ULL, 43ULL}) {
    const Snapshot sent = make_pattern(i);
    writer.publish(sent);
    WriterInfo info{};
    ASSERT_EQ(reader.read(c, &info), ReadResult::kOk);
    EXPECT_TRUE(core_matches(c, sent)) << i;
    EXPECT_EQ(info.writer_pid, static_cast<std::uint64_t>(getpid()));
  }
}

// Torn core reads: the words it takes are from one write, with a writer flat out.
TEST(Snapshot, NoTornCoreReadsUnderAFlatOutWriter) {
  constexpr std::uint64_t kReads = 2'000'000;
  constexpr auto kCap = 60s;
  SegmentName name;
  std::atomic<bool> stop{false};
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  writer.publish(make_pattern(1));
  std::thread writer_thread([&] {
    std::uint64_t i = 2;
    while (!stop.load(std::memory_order_relaxed))
      for (int k = 0; k < 1024; ++k) writer.publish(make_pattern(i++));
  });
  SnapshotReader reader({.name = name});
  SnapshotCore c{};
  std::uint64_t reads = 0, torn = 0, changes = 0;
  std::int64_t last = -1;
  const auto end = Clock::now() + kCap;
  while (reads < kReads && Clock::now() < end) {
    if (reader.read(c) != ReadResult::kOk) continue;
    ++reads;
    if (!core_matches(c, make_pattern(static_cast<std::uint64_t>(c.t_ns)))) ++torn;
    if (c.t_ns != last) ++changes;
    last = c.t_ns;
  }
  stop = true;
  writer_thread.join();
  std::printf("[ core stress ] %llu reads, %llu torn, %llu retries, %llu changes seen\n",
              static_cast<unsigned long long>(reads), static_cast<unsigned long long>(torn),
              static_cast<unsigned long long>(reader.retries()), static_cast<unsigned long long>(changes));
  EXPECT_GT(reader.retries(), 0U) << "writes overlapped copies, or the test proves nothing";
  EXPECT_GT(changes, 2U);
  EXPECT_EQ(torn, 0U);
  EXPECT_GE(reads, 100'000U);
}

TEST(Snapshot, LayoutOnDiskMatchesTheDocumentedOffsets) {
  // An independent reader: raw bytes at the documented offsets, no library code.
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  Snapshot sent{};
  sent.t_ns = 123456789;
  sent.q_d_n[0] = 1.0;
  sent.heading_rad = 2.5;
  sent.w_nd_d_rad_s[0] = 0.125;
  sent.state = ROTAHRS_STATE_PARKED;
  sent.status_flags = ROTAHRS_FLAG_HEADING_UNKNOWN;
  sent.commands_rejected = 7;
  sent.table_activity = ROTAHRS_TABLE_SCHEME;
  sent.step_phase = 0.75;
  sent.dds_imu_raw_samples = 11;
  sent.source = ROTAHRS_SOURCE_REPLAY;
  writer.publish(sent);

  const int fd = shm_open(("/" + name.str()).c_str(), O_RDONLY, 0);
  ASSERT_GE(fd, 0);
  unsigned char bytes[ROTAHRS_SHM_SEGMENT_SIZE];
  ASSERT_EQ(pread(fd, bytes, sizeof bytes, 0), static_cast<ssize_t>(sizeof bytes));
  close(fd);
  const auto u64 = [&](std::size_t off) {
    std::uint64_t v = 0;
    for (int b = 7; b >= 0; --b) v = (v << 8) | bytes[off + static_cast<std::size_t>(b)];  // little-endian
    return v;
  };
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(bytes), 8), "ROTAHRS1");
  EXPECT_EQ(u64(8), 4U);
  EXPECT_EQ(u64(16), 448U);
  EXPECT_EQ(u64(24), 320U);
  EXPECT_EQ(u64(64), 2U) << "one publish: seq 0 -> 1 -> 2";
  EXPECT_EQ(u64(128 + 0), 123456789U);
  EXPECT_EQ(u64(128 + 16), std::bit_cast<std::uint64_t>(1.0));
  EXPECT_EQ(u64(128 + 64), std::bit_cast<std::uint64_t>(2.5));
  EXPECT_EQ(u64(128 + 72), std::bit_cast<std::uint64_t>(0.125));
  EXPECT_EQ(u64(128 + 160), std::uint64_t{ROTAHRS_STATE_PARKED});
  EXPECT_EQ(u64(128 + 184), 1U << 6) << "HEADING_UNKNOWN is bit 6";
  EXPECT_EQ(u64(128 + 224), 7U);
  EXPECT_EQ(u64(128 + 232), std::uint64_t{ROTAHRS_TABLE_SCHEME});
  EXPECT_EQ(u64(128 + 264), std::bit_cast<std::uint64_t>(0.75));
  EXPECT_EQ(u64(128 + 304), 11U);
  EXPECT_EQ(u64(128 + 312), 2U) << "source (version 4): 2 = replay";
}

TEST(Snapshot, PermissionsAreExactlyWhatWasAskedWhateverTheUmask) {
  SegmentName name;
  const mode_t old_umask = umask(0077);  // would strip the group bit from a plain shm_open
  errno = 0;
  const group* g = getgrgid(getegid());
  ASSERT_NE(g, nullptr);
  {
    SnapshotWriter writer({.name = name, .mode = 0640, .group = g->gr_name});
    const struct stat st = stat_segment(name);
    EXPECT_EQ(st.st_mode & 07777, 0640U);
    EXPECT_EQ(st.st_gid, getegid());
    EXPECT_EQ(st.st_uid, geteuid());
  }
  {
    SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
    EXPECT_EQ(stat_segment(name).st_mode & 07777, 0600U) << "a fresh segment, not the old one's mode";
  }
  umask(old_umask);
  EXPECT_THROW(SnapshotWriter({.name = name, .mode = 0640, .group = "no-such-group-rotahrs"}), std::invalid_argument);
}

TEST(Snapshot, ReadersMapTheSegmentReadOnly) {
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  writer.publish(make_pattern(1));
  SnapshotReader reader({.name = name});
  Snapshot s{};
  ASSERT_EQ(reader.read(s), ReadResult::kOk);
  // The kernel's view of our mappings: the writer's is rw, the reader's r-.
  std::ifstream maps("/proc/self/maps");
  int read_only = 0, read_write = 0;
  for (std::string line; std::getline(maps, line);) {
    if (line.find("/dev/shm/" + name.str()) == std::string::npos) continue;
    const std::string perms = line.substr(line.find(' ') + 1, 4);
    if (perms == "r--s") ++read_only;
    if (perms == "rw-s") ++read_write;
  }
  EXPECT_EQ(read_only, 1);
  EXPECT_EQ(read_write, 1);
}

TEST(Snapshot, InvalidNamesAreRejectedWithTheName) {
  try {
    SnapshotReader reader({.name = "a/b"});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'a/b'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SnapshotWriter({.name = "", .mode = 0600, .group = {}}), std::invalid_argument);
}

TEST(Snapshot, NoSegmentMeansNoWriter) {
  SegmentName name;
  SnapshotReader reader({.name = name});
  Snapshot s{};
  EXPECT_EQ(reader.read(s), ReadResult::kNoWriter);
}

TEST(Snapshot, AnotherLayoutVersionIsReportedAsSuch) {
  SegmentName name;
  struct Case {
    std::uint64_t magic, version, segment_size, snapshot_size, reported_version;
  };
  const Case cases[] = {
      {ROTAHRS_SHM_MAGIC, 99, ROTAHRS_SHM_SEGMENT_SIZE, sizeof(Snapshot), 99},
      {ROTAHRS_SHM_MAGIC, 1, 360, 232, 1},  // what a version-1 rotahrsd writes
      {ROTAHRS_SHM_MAGIC, 2, 440, 312, 2},  // version 2: the same sizes, so only the version tells
      {ROTAHRS_SHM_MAGIC, 3, 440, 312, 3},  // version 3: one word short of 4
      {0x1234, ROTAHRS_SHM_LAYOUT_VERSION, ROTAHRS_SHM_SEGMENT_SIZE, sizeof(Snapshot), 0},  // not ours
  };
  for (const Case& c : cases) {
    const RawSegment segment(name, c.magic, c.version, c.segment_size, c.snapshot_size);
    SnapshotReader reader({.name = name});
    Snapshot s{};
    WriterInfo info{};
    info.layout_version = 12345;
    EXPECT_EQ(reader.read(s, &info), ReadResult::kVersionMismatch) << "magic " << c.magic << " version " << c.version;
    EXPECT_EQ(info.layout_version, c.reported_version) << "the version found, for the message";
  }
}

TEST(Snapshot, ASecondWriterIsRefusedWhileTheFirstLives) {
  SegmentName name;
  SnapshotWriter first({.name = name, .mode = 0600, .group = {}});
  first.publish(make_pattern(5));
  EXPECT_THROW(SnapshotWriter({.name = name, .mode = 0600, .group = {}}), std::runtime_error);
  EXPECT_THROW(SnapshotWriter::remove(name), std::runtime_error);
  SnapshotReader reader({.name = name});
  Snapshot s{};
  ASSERT_EQ(reader.read(s), ReadResult::kOk) << "the first writer's segment is untouched";
  EXPECT_EQ(s.t_ns, 5);
}

TEST(Snapshot, OldHeartbeatIsStaleWhileTheWriterLives) {
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  writer.publish(make_pattern(3));
  SnapshotReader reader({.name = name, .stale_after_ns = 20'000'000});
  Snapshot s{};
  std::this_thread::sleep_for(60ms);  // three times the stale limit
  EXPECT_EQ(reader.read(s), ReadResult::kStale);
  EXPECT_TRUE(check_pattern(s)) << "stale data is still a consistent copy";
  writer.heartbeat();
  EXPECT_EQ(reader.read(s), ReadResult::kOk);
}

TEST(Snapshot, ReaderReattachesAfterAnInProcessWriterRestart) {
  SegmentName name;
  SnapshotReader reader({.name = name, .identity_check_ns = 1});
  Snapshot s{};
  WriterInfo info{};
  {
    SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
    writer.publish(make_pattern(10));
    ASSERT_EQ(reader.read(s, &info), ReadResult::kOk);
    EXPECT_EQ(info.generation, 1U);
  }
  EXPECT_EQ(reader.read(s), ReadResult::kNoWriter) << "writer gone: its lock is free";
  SnapshotWriter restarted({.name = name, .mode = 0600, .group = {}});
  restarted.publish(make_pattern(11));
  ASSERT_EQ(reader.read(s, &info), ReadResult::kOk);
  EXPECT_EQ(s.t_ns, 11);
  EXPECT_EQ(info.generation, 2U);
}

// Writer killed with SIGKILL while publishing flat out; then restarted.
TEST(Snapshot, SigkilledWriterIsDetectedAndARestartIsPickedUp) {
  SegmentName name;
  SnapshotReader reader({.name = name, .stale_after_ns = 200'000'000});
  Snapshot s{};
  WriterInfo info{};
  std::uint64_t first_generation = 0;
  {
    ChildProcess writer({ROTAHRS_SNAPSHOT_PEER, "write", name, "30"});
    ASSERT_EQ(writer.read_line(10s), "ready");
    ASSERT_EQ(read_until(reader, ReadResult::kOk, 10s, s, &info), ReadResult::kOk);
    EXPECT_TRUE(check_pattern(s));
    EXPECT_EQ(info.writer_pid, static_cast<std::uint64_t>(writer.pid()));
    first_generation = info.generation;
    writer.kill_hard();
    const int status = writer.wait_exit();
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  // Bounded: seq odd -> retries run out -> lock probe; seq even -> heartbeat ages past 200 ms.
  EXPECT_EQ(read_until(reader, ReadResult::kNoWriter, 5s, s), ReadResult::kNoWriter);

  ChildProcess restarted({ROTAHRS_SNAPSHOT_PEER, "write", name, "30"});
  ASSERT_EQ(restarted.read_line(10s), "ready");
  ASSERT_EQ(read_until(reader, ReadResult::kOk, 10s, s, &info), ReadResult::kOk) << "re-attached by itself";
  EXPECT_TRUE(check_pattern(s));
  EXPECT_EQ(info.writer_pid, static_cast<std::uint64_t>(restarted.pid()));
  EXPECT_EQ(info.generation, first_generation + 1);
}

// Deterministic "mid-write": the peer leaves seq odd and keeps its heartbeat.
TEST(Snapshot, WriterDeadMidWriteIsNoWriterNotAHang) {
  SegmentName name;
  SnapshotReader reader({.name = name, .max_retries = 200});
  Snapshot s{};
  ChildProcess writer({ROTAHRS_SNAPSHOT_PEER, "stuck", name, "30"});
  ASSERT_EQ(writer.read_line(10s), "ready");
  EXPECT_EQ(reader.read(s), ReadResult::kBusy) << "alive writer, write never finishes";
  writer.kill_hard();
  writer.wait_exit();
  EXPECT_EQ(reader.read(s), ReadResult::kNoWriter) << "retries bounded, then the lock probe";
}

// The real check of the seqlock (ThreadSanitizer cannot see fences): >= 1e7
// verified copies across threads and another process, zero torn.
TEST(Snapshot, NoTornReadsUnderAFlatOutWriter) {
  constexpr std::uint64_t kThreadReads = 3'500'000;  // per in-process reader
  constexpr std::uint64_t kPeerReads = 3'500'000;
  constexpr int kThreads = 2;
  constexpr auto kCap = 120s;  // bounds the test even on a loaded machine
  SegmentName name;

  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> published{0};
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  writer.publish(make_pattern(1));
  std::thread writer_thread([&] {
    std::uint64_t i = 2;
    const auto end = Clock::now() + kCap;
    while (!stop.load(std::memory_order_relaxed) && Clock::now() < end) {
      for (int k = 0; k < 1024; ++k) writer.publish(make_pattern(i++));
    }
    published = i;
  });

  ChildProcess peer({ROTAHRS_SNAPSHOT_PEER, "read", name, std::to_string(kPeerReads), std::to_string(kCap.count())});
  struct Tally {
    std::uint64_t reads = 0, torn = 0, changes = 0, retries = 0;
  };
  std::vector<Tally> tallies(kThreads);
  std::vector<std::thread> readers;
  for (int t = 0; t < kThreads; ++t) {
    readers.emplace_back([&, t] {
      SnapshotReader reader({.name = name});
      Snapshot s{};
      std::int64_t last = -1;
      const auto end = Clock::now() + kCap;
      Tally& tally = tallies[static_cast<std::size_t>(t)];
      while (tally.reads < kThreadReads && Clock::now() < end) {
        for (int k = 0; k < 1024 && tally.reads < kThreadReads; ++k) {
          if (reader.read(s) != ReadResult::kOk) continue;
          ++tally.reads;
          if (!check_pattern(s)) ++tally.torn;
          if (s.t_ns != last) ++tally.changes;
          last = s.t_ns;
        }
      }
      tally.retries = reader.retries();
    });
  }
  for (auto& r : readers) r.join();
  ASSERT_EQ(peer.read_line(kCap + 10s).value_or(""), "ready");
  const std::string summary = peer.read_line(kCap + 10s).value_or("");
  EXPECT_EQ(peer.wait_exit(), 0);
  stop = true;
  writer_thread.join();

  unsigned long long peer_reads = 0, peer_torn = 1, peer_busy = 0, peer_other = 0, peer_retries = 0;
  ASSERT_EQ(std::sscanf(summary.c_str(), "reads=%llu torn=%llu busy=%llu other=%llu retries=%llu", &peer_reads,
                        &peer_torn, &peer_busy, &peer_other, &peer_retries),
            5)
      << summary;
  std::uint64_t total = peer_reads, torn = peer_torn, retries = peer_retries, changes = 0;
  for (const auto& t : tallies) {
    total += t.reads;
    torn += t.torn;
    retries += t.retries;
    changes += t.changes;
  }
  std::printf(
      "[ stress ] %llu verified reads (peer %llu), %llu torn, %llu seqlock retries, "
      "%llu snapshots published, %llu seen changing in-process\n",
      static_cast<unsigned long long>(total), peer_reads, static_cast<unsigned long long>(torn),
      static_cast<unsigned long long>(retries), static_cast<unsigned long long>(published.load()),
      static_cast<unsigned long long>(changes));
  // Evidence that writes really overlapped copies; otherwise the test proves nothing.
  EXPECT_GT(retries, 0U);
  EXPECT_GT(changes, 2U * kThreads);
  EXPECT_EQ(torn, 0U);
  EXPECT_GE(total, 10'000'000U);
}

// ---------------------------------------------------------------- faults (issue 12)

// Opening a FIFO read-only blocks until someone opens it for writing.
TEST(SnapshotFaults, AFifoAtTheNameIsRefusedByTheReaderNotAHang) {
  SegmentName name;
  ASSERT_EQ(mkfifo(shm_path(name).c_str(), 0600), 0);
  const Deadline deadline(10, "SnapshotReader::read of a FIFO");
  SnapshotReader reader({.name = name});
  Snapshot s{};
  WriterInfo info{};
  info.layout_version = 12345;
  EXPECT_EQ(reader.read(s, &info), ReadResult::kVersionMismatch);
  EXPECT_EQ(info.layout_version, 0U) << "not a rotahrs segment";
  EXPECT_EQ(reader.reason(), shm_path(name) + " is a FIFO, not a regular file");
}

TEST(SnapshotFaults, AFifoAtTheNameIsRefusedByTheCReaderNotAHang) {
  SegmentName name;
  ASSERT_EQ(mkfifo(shm_path(name).c_str(), 0600), 0);
  const Deadline deadline(10, "rotahrs_reader_read of a FIFO");
  rotahrs_reader* reader = rotahrs_reader_create(name.str().c_str(), 0, 0);
  ASSERT_NE(reader, nullptr);
  Snapshot s{};
  EXPECT_EQ(rotahrs_reader_read(reader, &s, nullptr), ROTAHRS_READ_VERSION_MISMATCH);
  EXPECT_EQ(std::string(rotahrs_reader_reason(reader)), shm_path(name) + " is a FIFO, not a regular file");
  rotahrs_reader_destroy(reader);
}

TEST(SnapshotFaults, AFifoAtTheNameIsRefusedByTheWriterNamingThePath) {
  SegmentName name;
  ASSERT_EQ(mkfifo(shm_path(name).c_str(), 0600), 0);
  const Deadline deadline(10, "SnapshotWriter over a FIFO");
  try {
    SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
    ADD_FAILURE() << "a writer started over a FIFO";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(shm_path(name)), std::string::npos) << what;
    EXPECT_NE(what.find("FIFO"), std::string::npos) << what;
  }
  struct stat st {};
  ASSERT_EQ(lstat(shm_path(name).c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "what is not a segment is left alone";
}

TEST(SnapshotFaults, ANameReplacedByAFifoAfterAttachingIsNotAHang) {
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  writer.publish(make_pattern(1));
  SnapshotReader reader({.name = name, .identity_check_ns = 1});
  Snapshot s{};
  ASSERT_EQ(reader.read(s), ReadResult::kOk);
  ASSERT_EQ(unlink(shm_path(name).c_str()), 0);
  ASSERT_EQ(mkfifo(shm_path(name).c_str(), 0600), 0);
  std::this_thread::sleep_for(1ms);
  const Deadline deadline(10, "the reader's identity check of a FIFO");
  EXPECT_EQ(reader.read(s), ReadResult::kVersionMismatch);
  EXPECT_EQ(reader.reason(), shm_path(name) + " is a FIFO, not a regular file");
}

// A segment nobody holds the writer lock on is no writer, whatever its heartbeat says.
TEST(SnapshotFaults, AHeartbeatWithoutTheWriterLockIsNoWriter) {
  SegmentName name;
  for (const std::int64_t ahead_ns : {std::int64_t{0}, std::int64_t{3600} * 1'000'000'000}) {
    const RawSegment segment(name, monotonic_ns() + ahead_ns);
    SnapshotReader reader({.name = name});
    Snapshot s{};
    EXPECT_EQ(reader.read(s), ReadResult::kNoWriter) << "heartbeat " << ahead_ns << " ns ahead, lock free";
    EXPECT_EQ(reader.reason().find("no process holds the writer lock on " + shm_path(name)), 0U) << reader.reason();
  }
}

TEST(SnapshotFaults, AHeartbeatInTheFutureIsNoWriterEvenWithTheLockHeld) {
  SegmentName name;
  const RawSegment segment(name, monotonic_ns() + std::int64_t{3600} * 1'000'000'000);
  ASSERT_EQ(flock(segment.fd(), LOCK_EX | LOCK_NB), 0);
  SnapshotReader reader({.name = name});
  Snapshot s{};
  EXPECT_EQ(reader.read(s), ReadResult::kNoWriter) << "an hour ahead of CLOCK_MONOTONIC: no live writer wrote it";
  EXPECT_NE(reader.reason().find("ms in the future"), std::string::npos) << reader.reason();
  // Within the tolerance, a writer's clock read just after ours: accepted.
  const RawSegment close_ahead(name, monotonic_ns() + kHeartbeatFutureToleranceNs / 2);
  ASSERT_EQ(flock(close_ahead.fd(), LOCK_EX | LOCK_NB), 0);
  SnapshotReader second({.name = name});
  EXPECT_EQ(second.read(s), ReadResult::kOk) << second.reason();
}

TEST(SnapshotFaults, AHandMadeSegmentWithTheLockAndAFreshHeartbeatIsOk) {
  // The counterpart of the two above: the rules accept what a writer does.
  SegmentName name;
  const RawSegment segment(name, monotonic_ns());
  ASSERT_EQ(flock(segment.fd(), LOCK_EX | LOCK_NB), 0);
  SnapshotReader reader({.name = name});
  Snapshot s{};
  EXPECT_EQ(reader.read(s), ReadResult::kOk);
  EXPECT_EQ(reader.reason(), "");
}

// As root everything is readable: the reader then runs as nobody.
TEST(SnapshotFaults, NoPermissionToOpenIsPermissionDeniedInBothReaders) {
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0000, .group = {}});
  writer.publish(make_pattern(1));
  ChildProcess reader(peer_as_other_user({"read-once", name}));
  const std::string out = all_output(reader);
  EXPECT_NE(out.find("result permission denied\n"), std::string::npos) << out;
  EXPECT_NE(out.find("c_result permission denied\n"), std::string::npos) << out;
  const std::string why = "reason permission denied: " + shm_path(name) + " (owner uid ";
  EXPECT_NE(out.find(why), std::string::npos) << out;
  EXPECT_NE(out.find("c_" + why), std::string::npos) << out;
  EXPECT_NE(out.find("mode 0000)"), std::string::npos) << out;
}

// A file of another user at the name: a non-root writer cannot replace it,
// and must say whose it is and what to do.
TEST(SnapshotFaults, ASegmentOfAnotherUserIsRefusedNamingItsOwner) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to make a file of another user than the writer";
  SegmentName name;
  for (const mode_t mode : {mode_t{0644}, mode_t{0600}}) {  // readable or not by the writer
    unlink(shm_path(name).c_str());
    const int fd = open(shm_path(name).c_str(), O_CREAT | O_EXCL | O_WRONLY, mode);
    ASSERT_GE(fd, 0);
    close(fd);
    ChildProcess writer(peer_as_other_user({"create", name}));
    const std::string out = all_output(writer);
    EXPECT_EQ(out.rfind("error ", 0), 0U) << out;
    EXPECT_NE(out.find(shm_path(name)), std::string::npos) << out;
    EXPECT_NE(out.find("uid 0 (root)"), std::string::npos) << out;
    EXPECT_NE(out.find("outputs.shm_name"), std::string::npos) << out;
    EXPECT_EQ(out.find("File exists"), std::string::npos) << out;
  }
}

// Issue 18: a local user must not pass a planted segment off as the daemon's.
TEST(SnapshotTrust, ASegmentOthersMayWriteIsRefusedAsForged) {
  SegmentName name;
  const RawSegment segment(name, monotonic_ns());
  ASSERT_EQ(flock(segment.fd(), LOCK_EX | LOCK_NB), 0);
  Snapshot s{};
  ASSERT_EQ(SnapshotReader({.name = name}).read(s), ReadResult::kOk) << "0600 and ours: the counterpart";
  for (const mode_t mode : {mode_t{0666}, mode_t{0620}, mode_t{0642}}) {
    ASSERT_EQ(fchmod(segment.fd(), mode), 0);
    SnapshotReader reader({.name = name});
    EXPECT_EQ(reader.read(s), ReadResult::kVersionMismatch) << std::oct << mode;
    char text[8];
    std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(mode));
    EXPECT_NE(reader.reason().find(shm_path(name) + " has mode " + text + ": others may write it"), std::string::npos)
        << reader.reason();
  }
}

TEST(SnapshotTrust, ASegmentOfAnUntrustedOwnerIsRefusedNamingTheOwner) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to give a segment to another user";
  SegmentName name;
  const RawSegment segment(name, monotonic_ns());
  ASSERT_EQ(flock(segment.fd(), LOCK_EX | LOCK_NB), 0);
  ASSERT_EQ(fchown(segment.fd(), 65534, 65534), 0);
  Snapshot s{};
  SnapshotReader reader({.name = name});
  EXPECT_EQ(reader.read(s), ReadResult::kVersionMismatch);
  EXPECT_NE(reader.reason().find(shm_path(name) + " is owned by uid 65534"), std::string::npos) << reader.reason();
  EXPECT_NE(reader.reason().find("refused as forged"), std::string::npos) << reader.reason();
  // The daemon's user named: trusted.
  SnapshotReader trusting({.name = name, .trusted_owner = "nobody"});
  EXPECT_EQ(trusting.read(s), ReadResult::kOk) << trusting.reason();
}

TEST(SnapshotTrust, AnotherUsersReaderRefusesRootsSegmentInBothReaders) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to read as another user";
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0644, .group = {}});
  writer.publish(make_pattern(1));
  ChildProcess reader(peer_as_other_user({"read-once", name}));
  const std::string out = all_output(reader);
  EXPECT_NE(out.find("result version mismatch\n"), std::string::npos) << out;
  EXPECT_NE(out.find("c_result version mismatch\n"), std::string::npos) << out;
  EXPECT_NE(out.find("is owned by uid 0 (root)"), std::string::npos) << out;
}

TEST(SnapshotTrust, ASegmentShorterThanTheLayoutIsRefusedWithoutMappingPastItsEnd) {
  SegmentName name;
  // A header that claims the full layout on a file cut to 200 bytes: mapping
  // 448 bytes and reading the snapshot would be SIGBUS.
  const RawSegment segment(name, monotonic_ns());
  ASSERT_EQ(flock(segment.fd(), LOCK_EX | LOCK_NB), 0);
  ASSERT_EQ(ftruncate(segment.fd(), 200), 0);
  SnapshotReader reader({.name = name});
  Snapshot s{};
  EXPECT_EQ(reader.read(s), ReadResult::kVersionMismatch);
  EXPECT_NE(reader.reason().find("sizes of another layout"), std::string::npos) << reader.reason();
}

extern "C" int rotahrs_c_reader_check(const char* name, char* error, unsigned long error_size);

TEST(SnapshotCApi, PlainCReaderSeesWhatWasPublished) {
  SegmentName name;
  SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
  Snapshot sent{};
  sent.t_ns = 1000;
  sent.heading_rad = 1.25;
  sent.state = ROTAHRS_STATE_RUNNING;
  sent.imu_samples = 77;
  // Every word the core read takes, and its neighbours, distinct.
  sent.output_count = 5;
  for (int i = 0; i < 4; ++i) sent.q_d_n[i] = 0.5;
  sent.pitch_rad = 0.1;
  sent.roll_rad = -0.2;
  for (int i = 0; i < 3; ++i) sent.w_nd_d_rad_s[i] = 1.0 + i;
  for (int i = 0; i < 3; ++i) sent.accel_d_m_s2[i] = 9.0;
  sent.mode = ROTAHRS_MODE_FIXED;
  sent.status_flags = ROTAHRS_FLAG_GYRO_CAL;
  writer.publish(sent);
  char error[256] = {};
  EXPECT_EQ(rotahrs_c_reader_check(name.str().c_str(), error, sizeof error), 0) << error;
}

}  // namespace
}  // namespace rotahrs::ipc
