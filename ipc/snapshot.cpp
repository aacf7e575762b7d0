#include "ipc/snapshot.hpp"

#include <fcntl.h>
#include <grp.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <bit>
#include <boost/interprocess/mapped_region.hpp>
#include <boost/interprocess/shared_memory_object.hpp>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace rotahrs::ipc {
namespace bip = boost::interprocess;
namespace {

constexpr std::size_t kWords = ROTAHRS_SNAPSHOT_WORDS;
using Words = std::array<std::uint64_t, kWords>;
static_assert(sizeof(Words) == sizeof(Snapshot));
// The seqlock relies on plain 8-byte loads: a lock-based or 16-byte atomic
// would write to (and fault on) the readers' read-only mapping.
static_assert(std::atomic_ref<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic_ref<std::uint64_t>::required_alignment <= 8);

constexpr std::size_t word(std::size_t byte_offset) { return byte_offset / 8; }

// Readers map the segment read-only; atomic loads of lock-free 8-byte words
// never write, so dropping const for atomic_ref is sound.
std::atomic_ref<std::uint64_t> at(const std::uint64_t* words, std::size_t index) {
  return std::atomic_ref<std::uint64_t>(const_cast<std::uint64_t*>(words)[index]);
}

std::int64_t now_ns(clockid_t clock) noexcept {
  timespec ts{};
  clock_gettime(clock, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

[[noreturn]] void fail_errno(const std::string& name, const char* what) {
  throw std::system_error(errno, std::generic_category(), "rotahrs snapshot '" + name + "': " + what);
}

gid_t group_id(const std::string& name, const std::string& group_name) {
  std::vector<char> buf(4096);
  struct group entry {};
  struct group* found = nullptr;
  int rc = 0;
  while ((rc = getgrnam_r(group_name.c_str(), &entry, buf.data(), buf.size(), &found)) == ERANGE) {
    buf.resize(buf.size() * 2);
  }
  if (rc != 0 || found == nullptr) {
    throw std::invalid_argument("rotahrs snapshot '" + name + "': unknown group '" + group_name + "'");
  }
  return found->gr_gid;
}

// Generation of a previous segment under this name (0 if none); refuses
// to go on if that segment's writer still holds its lock.
std::uint64_t previous_generation(const std::string& name) {
  try {
    bip::shared_memory_object old(bip::open_only, name.c_str(), bip::read_only);
    const int fd = old.get_mapping_handle().handle;
    if (flock(fd, LOCK_SH | LOCK_NB) != 0) {
      if (errno == EWOULDBLOCK) {
        throw std::runtime_error("rotahrs snapshot '" + name +
                                 "': another writer is running (it holds the segment lock)");
      }
      fail_errno(name, "flock probe of the old segment");
    }
    bip::offset_t size = 0;
    if (!old.get_size(size) || size < bip::offset_t{ROTAHRS_SHM_OFF_SNAPSHOT}) return 0;
    bip::mapped_region region(old, bip::read_only, 0, ROTAHRS_SHM_OFF_SNAPSHOT);
    const auto* words = static_cast<const std::uint64_t*>(region.get_address());
    if (at(words, word(ROTAHRS_SHM_OFF_MAGIC)).load(std::memory_order_acquire) != ROTAHRS_SHM_MAGIC) return 0;
    return at(words, word(ROTAHRS_SHM_OFF_GENERATION)).load(std::memory_order_relaxed);
  } catch (const bip::interprocess_exception&) {
    return 0;  // no old segment (or unreadable: it is removed below anyway)
  }
}

}  // namespace

const char* to_string(ReadResult result) { return rotahrs_read_result_name(static_cast<rotahrs_read_result>(result)); }

void check_segment_name(const std::string& name) {
  if (name.empty() || name.size() > 200 || name.find('/') != std::string::npos) {
    throw std::invalid_argument("rotahrs snapshot: segment name '" + name + "' must be 1..200 characters without '/'");
  }
}

// ---------------------------------------------------------------- writer

struct SnapshotWriter::Segment {
  bip::shared_memory_object shm;
  bip::mapped_region region;
};

SnapshotWriter::SnapshotWriter(const WriterOptions& options) : name_(options.name) {
  // 1. Validate everything before touching the old segment.
  check_segment_name(name_);
  constexpr auto kKeepGroup = static_cast<gid_t>(-1);  // fchown's "unchanged"
  const gid_t gid = options.group.empty() ? kKeepGroup : group_id(name_, options.group);

  // 2. Replace, never reuse: open_or_create would keep an old mode and contents.
  generation_ = previous_generation(name_) + 1;
  bip::shared_memory_object::remove(name_.c_str());
  segment_ = std::make_unique<Segment>();
  try {
    segment_->shm = bip::shared_memory_object(bip::create_only, name_.c_str(), bip::read_write,
                                              bip::permissions(static_cast<unsigned>(options.mode)));
  } catch (const bip::interprocess_exception& e) {
    throw std::runtime_error("rotahrs snapshot '" + name_ + "': cannot create: " + e.what());
  }
  const int fd = segment_->shm.get_mapping_handle().handle;

  // 3. Lock before anything is visible, and hold it for life: readers take
  //    a free lock as "writer gone".
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) fail_errno(name_, "flock");
  if (gid != kKeepGroup && fchown(fd, static_cast<uid_t>(-1), gid) != 0)
    fail_errno(name_, "fchown to the configured group");
  // Boost applies the mode with fchmod after creation; restate it in case
  // fchown cleared anything.
  if (fchmod(fd, options.mode) != 0) fail_errno(name_, "fchmod");

  // 4. Size and map; the kernel zero-fills, so seq starts at 0 (nothing published).
  try {
    segment_->shm.truncate(bip::offset_t{ROTAHRS_SHM_SEGMENT_SIZE});
    segment_->region = bip::mapped_region(segment_->shm, bip::read_write);
  } catch (const bip::interprocess_exception& e) {
    throw std::runtime_error("rotahrs snapshot '" + name_ + "': cannot size or map: " + e.what());
  }
  words_ = static_cast<std::uint64_t*>(segment_->region.get_address());

  // 5. Header, magic last (release) so a reader seeing the magic sees the rest.
  at(words_, word(ROTAHRS_SHM_OFF_LAYOUT_VERSION)).store(ROTAHRS_SHM_LAYOUT_VERSION, std::memory_order_relaxed);
  at(words_, word(ROTAHRS_SHM_OFF_SEGMENT_SIZE)).store(ROTAHRS_SHM_SEGMENT_SIZE, std::memory_order_relaxed);
  at(words_, word(ROTAHRS_SHM_OFF_SNAPSHOT_SIZE)).store(sizeof(Snapshot), std::memory_order_relaxed);
  at(words_, word(ROTAHRS_SHM_OFF_WRITER_PID)).store(static_cast<std::uint64_t>(getpid()), std::memory_order_relaxed);
  at(words_, word(ROTAHRS_SHM_OFF_WRITER_START))
      .store(static_cast<std::uint64_t>(now_ns(CLOCK_REALTIME)), std::memory_order_relaxed);
  at(words_, word(ROTAHRS_SHM_OFF_GENERATION)).store(generation_, std::memory_order_relaxed);
  heartbeat();
  at(words_, word(ROTAHRS_SHM_OFF_MAGIC)).store(ROTAHRS_SHM_MAGIC, std::memory_order_release);
}

// The segment stays behind, unlocked, so the next writer continues its
// generation count. A zero heartbeat makes readers probe the lock at once.
SnapshotWriter::~SnapshotWriter() { at(words_, word(ROTAHRS_SHM_OFF_HEARTBEAT)).store(0, std::memory_order_release); }

bool SnapshotWriter::remove(const std::string& name) {
  check_segment_name(name);
  previous_generation(name);  // throws if a live writer holds it
  return bip::shared_memory_object::remove(name.c_str());
}

void SnapshotWriter::heartbeat() noexcept {
  at(words_, word(ROTAHRS_SHM_OFF_HEARTBEAT))
      .store(static_cast<std::uint64_t>(now_ns(CLOCK_MONOTONIC)), std::memory_order_release);
}

void SnapshotWriter::publish(const Snapshot& snapshot) noexcept {
  const auto words = std::bit_cast<Words>(snapshot);
  std::uint64_t* payload = words_ + word(ROTAHRS_SHM_OFF_SNAPSHOT);
  // Seqlock write (Boehm 2012): odd seq, release fence, relaxed stores, even seq (release).
  auto seq = at(words_, word(ROTAHRS_SHM_OFF_SEQ));
  seq.store(seq_ + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  for (std::size_t i = 0; i < kWords; ++i) at(payload, i).store(words[i], std::memory_order_relaxed);
  seq_ += 2;
  seq.store(seq_, std::memory_order_release);
  heartbeat();
}

// ---------------------------------------------------------------- reader

struct SnapshotReader::Mapping {
  bip::shared_memory_object shm;
  bip::mapped_region region;
  const std::uint64_t* words = nullptr;
  dev_t dev = 0;
  ino_t ino = 0;
  int fd() const { return shm.get_mapping_handle().handle; }
};

SnapshotReader::SnapshotReader(ReaderOptions options) : options_(std::move(options)) {
  check_segment_name(options_.name);
  if (options_.stale_after_ns <= 0 || options_.max_retries == 0 || options_.identity_check_ns <= 0) {
    throw std::invalid_argument("rotahrs snapshot reader '" + options_.name +
                                "': stale_after_ns, max_retries and identity_check_ns must be > 0");
  }
  shm_path_ = "/" + options_.name;
}

SnapshotReader::~SnapshotReader() = default;

ReadResult SnapshotReader::attach() {
  mapping_.reset();
  auto m = std::make_unique<Mapping>();
  try {
    m->shm = bip::shared_memory_object(bip::open_only, options_.name.c_str(), bip::read_only);
    bip::offset_t size = 0;
    // Too small: created but not yet sized by a starting writer.
    if (!m->shm.get_size(size) || size < bip::offset_t{ROTAHRS_SHM_OFF_SNAPSHOT}) return ReadResult::kNoWriter;
    m->region = bip::mapped_region(m->shm, bip::read_only);
  } catch (const bip::interprocess_exception&) {
    return ReadResult::kNoWriter;
  }
  m->words = static_cast<const std::uint64_t*>(m->region.get_address());
  struct stat st {};
  if (fstat(m->fd(), &st) != 0) return ReadResult::kNoWriter;
  m->dev = st.st_dev;
  m->ino = st.st_ino;

  const std::uint64_t magic = at(m->words, word(ROTAHRS_SHM_OFF_MAGIC)).load(std::memory_order_acquire);
  if (magic == 0) return ReadResult::kNoWriter;  // a writer is still initialising it
  const std::uint64_t version = at(m->words, word(ROTAHRS_SHM_OFF_LAYOUT_VERSION)).load(std::memory_order_relaxed);
  const std::uint64_t segment_size = at(m->words, word(ROTAHRS_SHM_OFF_SEGMENT_SIZE)).load(std::memory_order_relaxed);
  const std::uint64_t snapshot_size = at(m->words, word(ROTAHRS_SHM_OFF_SNAPSHOT_SIZE)).load(std::memory_order_relaxed);
  found_version_ = magic == ROTAHRS_SHM_MAGIC ? version : 0;
  if (magic != ROTAHRS_SHM_MAGIC || version != ROTAHRS_SHM_LAYOUT_VERSION || snapshot_size != sizeof(Snapshot) ||
      segment_size < ROTAHRS_SHM_SEGMENT_SIZE || m->region.get_size() < ROTAHRS_SHM_SEGMENT_SIZE) {
    return ReadResult::kVersionMismatch;
  }
  mapping_ = std::move(m);
  last_identity_check_ns_ = now_ns(CLOCK_MONOTONIC);
  return ReadResult::kOk;
}

bool SnapshotReader::writer_alive() const {
  // A shared lock is granted only if no exclusive lock is held; release it at once.
  if (flock(mapping_->fd(), LOCK_SH | LOCK_NB) == 0) {
    flock(mapping_->fd(), LOCK_UN);
    return false;
  }
  return errno == EWOULDBLOCK;
}

bool SnapshotReader::name_still_ours() const {
  const int fd = shm_open(shm_path_.c_str(), O_RDONLY, 0);
  if (fd < 0) return false;
  struct stat st {};
  const bool same = fstat(fd, &st) == 0 && st.st_dev == mapping_->dev && st.st_ino == mapping_->ino;
  close(fd);
  return same;
}

ReadResult SnapshotReader::copy(Snapshot& out) {
  const std::uint64_t* payload = mapping_->words + word(ROTAHRS_SHM_OFF_SNAPSHOT);
  const auto seq = at(mapping_->words, word(ROTAHRS_SHM_OFF_SEQ));
  Words words{};
  for (unsigned attempt = 0; attempt < options_.max_retries; ++attempt) {
    // Seqlock read (Boehm 2012): seq (acquire), relaxed loads, acquire fence, seq again.
    const std::uint64_t before = seq.load(std::memory_order_acquire);
    if (before & 1U) {
      ++retries_;
      cpu_relax();
      continue;
    }
    for (std::size_t i = 0; i < kWords; ++i) words[i] = at(payload, i).load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (seq.load(std::memory_order_relaxed) == before) {
      out = std::bit_cast<Snapshot>(words);
      return before == 0 ? ReadResult::kStale : ReadResult::kOk;  // 0: nothing published yet
    }
    ++retries_;
    cpu_relax();
  }
  return ReadResult::kBusy;
}

ReadResult SnapshotReader::read(Snapshot& out, WriterInfo* info) {
  const std::int64_t now = now_ns(CLOCK_MONOTONIC);
  // 1. Attach, or re-attach if a new writer has replaced the segment.
  if (mapping_ && now - last_identity_check_ns_ >= options_.identity_check_ns) {
    last_identity_check_ns_ = now;
    if (!name_still_ours()) mapping_.reset();
  }
  if (!mapping_) {
    const ReadResult attached = attach();
    if (attached == ReadResult::kVersionMismatch && info != nullptr) {
      *info = WriterInfo{};
      info->layout_version = found_version_;
    }
    if (attached != ReadResult::kOk) return attached;
  }

  // 2. Copy under the seqlock.
  ReadResult result = copy(out);
  const std::int64_t heartbeat_ns =
      static_cast<std::int64_t>(at(mapping_->words, word(ROTAHRS_SHM_OFF_HEARTBEAT)).load(std::memory_order_acquire));
  if (info != nullptr) {
    info->generation = at(mapping_->words, word(ROTAHRS_SHM_OFF_GENERATION)).load(std::memory_order_relaxed);
    info->writer_pid = at(mapping_->words, word(ROTAHRS_SHM_OFF_WRITER_PID)).load(std::memory_order_relaxed);
    info->writer_start_realtime_ns = static_cast<std::int64_t>(
        at(mapping_->words, word(ROTAHRS_SHM_OFF_WRITER_START)).load(std::memory_order_relaxed));
    info->heartbeat_age_ns = now_ns(CLOCK_MONOTONIC) - heartbeat_ns;
    info->layout_version = found_version_;
  }

  // 3. Liveness: only an old heartbeat or a seq stuck odd costs a lock probe.
  const bool heartbeat_old = now - heartbeat_ns > options_.stale_after_ns;
  if (heartbeat_old || result == ReadResult::kBusy) {
    if (!writer_alive()) {
      mapping_.reset();  // the next read looks for a restarted writer
      return ReadResult::kNoWriter;
    }
    if (heartbeat_old && result == ReadResult::kOk) result = ReadResult::kStale;
  }
  return result;
}

}  // namespace rotahrs::ipc
