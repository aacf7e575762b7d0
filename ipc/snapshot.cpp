#include "ipc/snapshot.hpp"

#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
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
#include <cstddef>
#include <cstring>
#include <iomanip>
#include <sstream>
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

[[noreturn]] void fail_errno(const std::string& name, const std::string& what) {
  throw std::system_error(errno, std::generic_category(), "rotahrs snapshot '" + name + "': " + what);
}

// Closes on every exit path.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) close(fd);
  }
};

// getpwuid_r, getgrgid_r, getgrnam_r with a buffer that grows until the entry fits.
template <class Entry, class Lookup>
const Entry* look_up(Entry& entry, std::vector<char>& buf, Lookup lookup) {
  Entry* found = nullptr;
  int rc = 0;
  while ((rc = lookup(&entry, buf.data(), buf.size(), &found)) == ERANGE) buf.resize(buf.size() * 2);
  return rc == 0 ? found : nullptr;
}

// "uid 1001 (alice)", "gid 0 (root)": the number, and the name if the system has one.
template <class Id, class Entry>
std::string describe_id(const char* kind, Id id, int (*by_id)(Id, Entry*, char*, std::size_t, Entry**),
                        char* Entry::*name) {
  std::vector<char> buf(4096);
  Entry entry{};
  const Entry* e =
      look_up(entry, buf, [&](Entry* en, char* b, std::size_t n, Entry** r) { return by_id(id, en, b, n, r); });
  return std::string(kind) + " " + std::to_string(id) + " (" + (e ? e->*name : "unknown") + ")";
}

std::string describe_user(uid_t uid) { return describe_id("uid", uid, &getpwuid_r, &passwd::pw_name); }
std::string describe_group(gid_t gid) { return describe_id("gid", gid, &getgrgid_r, &group::gr_name); }

gid_t group_id(const std::string& name, const std::string& group_name) {
  std::vector<char> buf(4096);
  struct group entry {};
  const group* g = look_up(entry, buf, [&group_name](group* e, char* b, std::size_t n, group** r) {
    return getgrnam_r(group_name.c_str(), e, b, n, r);
  });
  if (g == nullptr) {
    throw std::invalid_argument("rotahrs snapshot '" + name + "': unknown group '" + group_name + "'");
  }
  return g->gr_gid;
}

const char* file_type(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISLNK(mode)) return "a symbolic link";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  return "an unknown kind of file";
}

// "/dev/shm/rotahrs is a FIFO, not a regular file".
std::string not_a_regular_file(const std::string& path, mode_t mode) {
  return path + " is " + file_type(mode) + ", not a regular file";
}

// Opens the object at the name read-only without ever blocking: a FIFO at
// the name would block a plain read-only open until someone opens it for
// writing. glibc's shm_open adds O_NOFOLLOW (a symbolic link fails, ELOOP).
int open_without_blocking(const std::string& name) {
  return shm_open(("/" + name).c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC, 0);
}

// The advice every refusal of the writer ends with.
std::string remove_or_rename(const std::string& path) {
  return "remove it (rm " + path + ", as its owner or root) or choose another name (rotahrsd: outputs.shm_name)";
}

[[noreturn]] void refuse_not_regular(const std::string& name, mode_t mode) {
  const std::string path = segment_path(name);
  throw std::runtime_error("rotahrs snapshot '" + name + "': " + not_a_regular_file(path, mode) +
                           ", so not a rotahrs segment: " + remove_or_rename(path));
}

// A file of another user where the segment goes: /dev/shm is sticky, so only
// its owner (or root) can remove it.
[[noreturn]] void refuse_foreign(const std::string& name, const struct stat& st) {
  const std::string path = segment_path(name);
  throw std::runtime_error("rotahrs snapshot '" + name + "': " + path + " belongs to " + describe_user(st.st_uid) +
                           ", not to this user (" + describe_user(geteuid()) +
                           "), who cannot replace it: " + remove_or_rename(path));
}

// Generation of a previous segment under this name (0 if none); refuses
// to go on if that segment's writer still holds its lock, or if the name
// is something else than a regular file.
std::uint64_t previous_generation(const std::string& name) {
  const std::string path = segment_path(name);
  const Fd old{open_without_blocking(name)};
  struct stat st {};
  if (old.fd < 0) {
    const int err = errno;
    if (err == ENOENT || err == EACCES) return 0;  // none, or unreadable: replacing it says whose it is
    if (err == ELOOP && lstat(path.c_str(), &st) == 0) refuse_not_regular(name, st.st_mode);
    errno = err;
    fail_errno(name, "open " + path);
  }
  if (fstat(old.fd, &st) != 0) fail_errno(name, "fstat " + path);
  if (!S_ISREG(st.st_mode)) refuse_not_regular(name, st.st_mode);
  if (flock(old.fd, LOCK_SH | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK) {
      throw std::runtime_error("rotahrs snapshot '" + name + "': another writer is running (it holds the lock on " +
                               path + ")");
    }
    fail_errno(name, "flock probe of " + path);
  }
  std::uint64_t header[ROTAHRS_SHM_OFF_SEQ / 8] = {};  // the writer is gone: plain reads suffice
  if (pread(old.fd, header, sizeof header, 0) != static_cast<ssize_t>(sizeof header)) return 0;
  if (header[word(ROTAHRS_SHM_OFF_MAGIC)] != ROTAHRS_SHM_MAGIC) return 0;
  return header[word(ROTAHRS_SHM_OFF_GENERATION)];
}

// Removes the old object so that a fresh one can be created.
void unlink_old_segment(const std::string& name) {
  if (shm_unlink(("/" + name).c_str()) == 0 || errno == ENOENT) return;
  const int err = errno;
  const std::string path = segment_path(name);
  struct stat st {};
  if ((err == EPERM || err == EACCES) && lstat(path.c_str(), &st) == 0 && st.st_uid != geteuid())
    refuse_foreign(name, st);
  errno = err;
  fail_errno(name, "remove the old " + path);
}

// A lock probe: a shared lock is granted only if no exclusive lock is held; release it at once.
bool writer_holds_lock(int fd) {
  if (flock(fd, LOCK_SH | LOCK_NB) == 0) {
    flock(fd, LOCK_UN);
    return false;
  }
  return errno == EWOULDBLOCK;
}

// a - b without overflow for any two heartbeats (a garbage one included).
std::int64_t difference(std::int64_t a, std::int64_t b) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
}

std::string milliseconds(std::int64_t ns) {
  std::ostringstream o;
  o << static_cast<double>(ns) * 1e-6 << " ms";
  return o.str();
}

}  // namespace

const char* to_string(ReadResult result) { return rotahrs_read_result_name(static_cast<rotahrs_read_result>(result)); }

std::string segment_path(const std::string& name) { return "/dev/shm/" + name; }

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
  unlink_old_segment(name_);
  segment_ = std::make_unique<Segment>();
  try {
    segment_->shm = bip::shared_memory_object(bip::create_only, name_.c_str(), bip::read_write,
                                              bip::permissions(static_cast<unsigned>(options.mode)));
  } catch (const bip::interprocess_exception& e) {
    // Only a writer starting at the same moment can have put a file there since.
    const std::string path = segment_path(name_);
    struct stat st {};
    const std::string owner =
        lstat(path.c_str(), &st) == 0
            ? " (it exists again, " + std::string(file_type(st.st_mode)) + " of " + describe_user(st.st_uid) + ")"
            : "";
    throw std::runtime_error("rotahrs snapshot '" + name_ + "': cannot create " + path + ": " + e.what() + owner);
  }
  const int fd = segment_->shm.get_mapping_handle().handle;

  // 3. Lock before anything is visible, and hold it for life: readers take
  //    a free lock as "writer gone".
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) fail_errno(name_, "flock " + segment_path(name_));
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
  Fd file;
  void* address = MAP_FAILED;
  std::size_t size = 0;
  const std::uint64_t* words = nullptr;
  dev_t dev = 0;
  ino_t ino = 0;
  int fd() const { return file.fd; }
  ~Mapping() {
    if (address != MAP_FAILED) munmap(address, size);
  }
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

namespace {
// Why a segment with this owner and mode is not the daemon's; empty if it may be.
std::string untrusted(const struct stat& st, const std::string& trusted_owner) {
  uid_t daemon_uid = static_cast<uid_t>(-1);
  if (!trusted_owner.empty()) {
    passwd pw{};
    passwd* found = nullptr;
    std::array<char, 4096> buf{};
    if (getpwnam_r(trusted_owner.c_str(), &pw, buf.data(), buf.size(), &found) == 0 && found != nullptr)
      daemon_uid = found->pw_uid;
  }
  std::ostringstream mode;
  mode << std::oct << std::setw(4) << std::setfill('0') << (st.st_mode & 07777);
  if (st.st_uid != daemon_uid && st.st_uid != geteuid()) {
    return "is owned by " + describe_user(st.st_uid) + ", not by the daemon user '" + trusted_owner + "' or " +
           describe_user(geteuid()) + ": refused as forged (another owner: choose it with --shm-owner)";
  }
  if ((st.st_mode & 022) != 0)
    return "has mode " + mode.str() +
           ": others may write it, so it is refused as forged (rotahrsd sets outputs.shm_mode)";
  return {};
}
}  // namespace

ReadResult SnapshotReader::attach() {
  mapping_.reset();
  const std::string path = segment_path(options_.name);
  auto m = std::make_unique<Mapping>();
  m->file.fd = open_without_blocking(options_.name);
  struct stat st {};
  if (m->fd() < 0) {
    const int err = errno;
    const bool seen = lstat(path.c_str(), &st) == 0;
    if (err == EACCES) {
      reason_ = "permission denied: " + path;
      if (seen) {
        std::ostringstream mode;
        mode << std::oct << std::setw(4) << std::setfill('0') << (st.st_mode & 07777);
        reason_ += " (owner " + describe_user(st.st_uid) + ", group " + describe_group(st.st_gid) + ", mode " +
                   mode.str() + ")";
      }
      return ReadResult::kPermissionDenied;
    }
    if (err == ELOOP && seen) {
      found_version_ = 0;
      reason_ = not_a_regular_file(path, st.st_mode);
      return ReadResult::kVersionMismatch;
    }
    reason_ = err == ENOENT ? "no segment " + path : "cannot open " + path + ": " + std::strerror(err);
    return ReadResult::kNoWriter;
  }
  if (fstat(m->fd(), &st) != 0) {
    reason_ = "cannot fstat " + path + ": " + std::strerror(errno);
    return ReadResult::kNoWriter;
  }
  if (!S_ISREG(st.st_mode)) {
    found_version_ = 0;
    reason_ = not_a_regular_file(path, st.st_mode);
    return ReadResult::kVersionMismatch;
  }
  if (const std::string why = untrusted(st, options_.trusted_owner); !why.empty()) {
    found_version_ = 0;
    reason_ = path + " " + why;
    return ReadResult::kVersionMismatch;
  }
  m->dev = st.st_dev;
  m->ino = st.st_ino;
  // Too small: created but not yet sized by a starting writer.
  if (st.st_size < off_t{ROTAHRS_SHM_OFF_SNAPSHOT}) {
    reason_ = path + " is being created by a starting writer";
    return ReadResult::kNoWriter;
  }
  m->size = static_cast<std::size_t>(st.st_size);
  m->address = mmap(nullptr, m->size, PROT_READ, MAP_SHARED, m->fd(), 0);
  if (m->address == MAP_FAILED) {
    reason_ = "cannot map " + path + ": " + std::strerror(errno);
    return ReadResult::kNoWriter;
  }
  m->words = static_cast<const std::uint64_t*>(m->address);

  const std::uint64_t magic = at(m->words, word(ROTAHRS_SHM_OFF_MAGIC)).load(std::memory_order_acquire);
  if (magic == 0) {
    reason_ = path + " is being initialised by a starting writer";
    return ReadResult::kNoWriter;
  }
  const std::uint64_t version = at(m->words, word(ROTAHRS_SHM_OFF_LAYOUT_VERSION)).load(std::memory_order_relaxed);
  const std::uint64_t segment_size = at(m->words, word(ROTAHRS_SHM_OFF_SEGMENT_SIZE)).load(std::memory_order_relaxed);
  const std::uint64_t snapshot_size = at(m->words, word(ROTAHRS_SHM_OFF_SNAPSHOT_SIZE)).load(std::memory_order_relaxed);
  found_version_ = magic == ROTAHRS_SHM_MAGIC ? version : 0;
  if (magic != ROTAHRS_SHM_MAGIC || version != ROTAHRS_SHM_LAYOUT_VERSION || snapshot_size != sizeof(Snapshot) ||
      segment_size < ROTAHRS_SHM_SEGMENT_SIZE || m->size < ROTAHRS_SHM_SEGMENT_SIZE) {
    reason_ = magic != ROTAHRS_SHM_MAGIC              ? path + " is not a rotahrs snapshot (wrong magic)"
              : version != ROTAHRS_SHM_LAYOUT_VERSION ? path + " has layout version " + std::to_string(version)
                                                      : path + " has the sizes of another layout";
    return ReadResult::kVersionMismatch;
  }
  // Whatever the heartbeat says, a segment whose lock nobody holds has no writer.
  if (!writer_holds_lock(m->fd())) {
    reason_ = "no process holds the writer lock on " + path + " (left by a writer that has exited)";
    return ReadResult::kNoWriter;
  }
  mapping_ = std::move(m);
  last_identity_check_ns_ = now_ns(CLOCK_MONOTONIC);
  return ReadResult::kOk;
}

bool SnapshotReader::writer_alive() const { return writer_holds_lock(mapping_->fd()); }

bool SnapshotReader::name_still_ours() const {
  const Fd fd{open_without_blocking(options_.name)};
  if (fd.fd < 0) return false;
  struct stat st {};
  return fstat(fd.fd, &st) == 0 && st.st_dev == mapping_->dev && st.st_ino == mapping_->ino;
}

template <class Load>
ReadResult SnapshotReader::seqlock_read(Load&& load) {
  const std::uint64_t* payload = mapping_->words + word(ROTAHRS_SHM_OFF_SNAPSHOT);
  const auto seq = at(mapping_->words, word(ROTAHRS_SHM_OFF_SEQ));
  for (unsigned attempt = 0; attempt < options_.max_retries; ++attempt) {
    // seq (acquire), relaxed loads, acquire fence, seq again.
    const std::uint64_t before = seq.load(std::memory_order_acquire);
    if (before & 1U) {
      ++retries_;
      cpu_relax();
      continue;
    }
    load(payload);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (seq.load(std::memory_order_relaxed) == before)
      return before == 0 ? ReadResult::kStale : ReadResult::kOk;  // 0: nothing published yet
    ++retries_;
    cpu_relax();
  }
  return ReadResult::kBusy;
}

ReadResult SnapshotReader::copy(Snapshot& out) {
  Words words{};
  const ReadResult r = seqlock_read([&](const std::uint64_t* payload) {
    for (std::size_t i = 0; i < kWords; ++i) words[i] = at(payload, i).load(std::memory_order_relaxed);
  });
  if (r != ReadResult::kBusy) out = std::bit_cast<Snapshot>(words);
  return r;
}

// The core's words, where the snapshot has them.
constexpr std::size_t kCoreLeadWords = offsetof(Snapshot, accel_d_m_s2) / 8;  // t_ns .. w_nd_d_rad_s
static_assert(offsetof(SnapshotCore, state) == 8 * kCoreLeadWords && kCoreLeadWords == 12 &&
                  offsetof(Snapshot, w_nd_d_rad_s) == 8 * (kCoreLeadWords - 3) && sizeof(SnapshotCore) == 8 * 14,
              "SnapshotCore: the snapshot's leading words, then state and status_flags");

ReadResult SnapshotReader::copy(SnapshotCore& out) {
  std::array<std::uint64_t, kCoreLeadWords + 2> words{};
  const ReadResult r = seqlock_read([&](const std::uint64_t* payload) {
    for (std::size_t i = 0; i < kCoreLeadWords; ++i) words[i] = at(payload, i).load(std::memory_order_relaxed);
    words[kCoreLeadWords] = at(payload, offsetof(Snapshot, state) / 8).load(std::memory_order_relaxed);
    words[kCoreLeadWords + 1] = at(payload, offsetof(Snapshot, status_flags) / 8).load(std::memory_order_relaxed);
  });
  if (r != ReadResult::kBusy) out = std::bit_cast<SnapshotCore>(words);
  return r;
}

template <class Out>
ReadResult SnapshotReader::checked_read(Out& out, WriterInfo* info) {
  const std::int64_t now = now_ns(CLOCK_MONOTONIC);
  // 1. Attach, or re-attach if a new writer has replaced the segment or the
  //    writer's lock is free (attach then says "no writer").
  if (mapping_ && now - last_identity_check_ns_ >= options_.identity_check_ns) {
    last_identity_check_ns_ = now;
    if (!name_still_ours() || !writer_alive()) mapping_.reset();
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
    info->heartbeat_age_ns = difference(now_ns(CLOCK_MONOTONIC), heartbeat_ns);
    info->layout_version = found_version_;
  }

  // 3. A heartbeat ahead of our clock (taken again: the writer may have
  //    beaten after `now`) was not written by a live writer here.
  if (heartbeat_ns > now && heartbeat_ns - now > kHeartbeatFutureToleranceNs) {
    const std::int64_t ahead_ns = difference(heartbeat_ns, now_ns(CLOCK_MONOTONIC));
    if (ahead_ns > kHeartbeatFutureToleranceNs) {
      reason_ = "the heartbeat of " + segment_path(options_.name) + " is " + milliseconds(ahead_ns) +
                " in the future: not written by a live writer on this computer";
      mapping_.reset();
      return ReadResult::kNoWriter;
    }
  }

  // 4. Liveness: only an old heartbeat or a seq stuck odd costs a lock probe.
  const bool heartbeat_old = heartbeat_ns < now - options_.stale_after_ns;
  if (heartbeat_old || result == ReadResult::kBusy) {
    if (!writer_alive()) {
      reason_ = "no process holds the writer lock on " + segment_path(options_.name) + " (the writer has exited)";
      mapping_.reset();  // the next read looks for a restarted writer
      return ReadResult::kNoWriter;
    }
    if (heartbeat_old && result == ReadResult::kOk) result = ReadResult::kStale;
  }
  switch (result) {
    case ReadResult::kOk:
      reason_.clear();
      break;
    case ReadResult::kStale:
      reason_ = heartbeat_old ? "heartbeat " + milliseconds(difference(now, heartbeat_ns)) +
                                    " old: the writer is alive but not publishing"
                              : "the writer is alive but has published nothing yet";
      break;
    case ReadResult::kBusy:
      reason_ = segment_path(options_.name) + " kept changing during " + std::to_string(options_.max_retries) +
                " read attempts";
      break;
    default:
      break;
  }
  return result;
}

ReadResult SnapshotReader::read(Snapshot& out, WriterInfo* info) { return checked_read(out, info); }
ReadResult SnapshotReader::read(SnapshotCore& out, WriterInfo* info) { return checked_read(out, info); }

}  // namespace rotahrs::ipc
