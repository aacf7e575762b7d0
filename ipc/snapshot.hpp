#pragma once
// Shared-memory snapshot of the latest estimator output: one writer (the
// daemon's estimator thread), any number of readers in other processes.
// Layout: ipc/rotahrs_snapshot.h and docs/snapshot-layout.md.
//
// Consistency is a seqlock over 8-byte atomic words (docs/design.md sec. 13.1):
// the writer never waits for readers, readers retry a bounded number of times.
// Liveness: the writer holds an exclusive flock on the segment for its whole
// life and refreshes a CLOCK_MONOTONIC heartbeat; readers probe both.
#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>

#include "ipc/rotahrs_snapshot.h"

namespace rotahrs::ipc {

using Snapshot = ::rotahrs_snapshot;

// The core words a control loop reads at high rate (ipc/rotahrs_snapshot.h).
using SnapshotCore = ::rotahrs_snapshot_core;
using WriterInfo = ::rotahrs_writer_info;

enum class ReadResult {
  kOk = ROTAHRS_READ_OK,
  kStale = ROTAHRS_READ_STALE,
  kNoWriter = ROTAHRS_READ_NO_WRITER,
  kVersionMismatch = ROTAHRS_READ_VERSION_MISMATCH,
  kBusy = ROTAHRS_READ_BUSY,
  kPermissionDenied = ROTAHRS_READ_PERMISSION_DENIED,
};
const char* to_string(ReadResult result);

struct WriterOptions {
  std::string name = ROTAHRS_SHM_DEFAULT_NAME;  // shm_open name without '/'
  mode_t mode = 0640;                           // exactly this, whatever the umask
  std::string group;                            // group owner by name; empty keeps the process's
};

class SnapshotWriter {
 public:
  // Refuses (std::runtime_error naming the segment's path) if another live
  // writer holds the name, if the name is not a regular file (a FIFO, say:
  // never opened blocking), or if it is another user's file this user cannot
  // replace (the message names its owner and what to do); otherwise removes
  // any old segment and creates a fresh one with generation = old generation
  // + 1. Allocates; call before real time.
  explicit SnapshotWriter(const WriterOptions& options);
  ~SnapshotWriter();  // releases the lock: readers see "no writer" at once

  // Removes a segment left by a writer that has exited (tests, uninstall);
  // throws if a live writer holds it. False if there was none.
  static bool remove(const std::string& name);
  SnapshotWriter(const SnapshotWriter&) = delete;
  SnapshotWriter& operator=(const SnapshotWriter&) = delete;

  // Real-time safe: no allocation, no lock, no system call but the vDSO clock.
  // Also refreshes the heartbeat.
  void publish(const Snapshot& snapshot) noexcept;
  // Call at >= 10 Hz when nothing is published (e.g. while starting or parked)
  // so readers do not report "stale".
  void heartbeat() noexcept;

  std::uint64_t generation() const noexcept { return generation_; }
  const std::string& name() const noexcept { return name_; }

 private:
  struct Segment;
  std::string name_;
  std::uint64_t generation_ = 0;
  std::uint64_t seq_ = 0;  // the writer's own copy: it is the only one changing seq
  std::unique_ptr<Segment> segment_;
  std::uint64_t* words_ = nullptr;  // the mapping, as 8-byte words
};

struct ReaderOptions {
  std::string name = ROTAHRS_SHM_DEFAULT_NAME;
  std::int64_t stale_after_ns = 500'000'000;     // heartbeat older than this: stale or dead
  unsigned max_retries = 1000;                   // seqlock attempts per read
  std::int64_t identity_check_ns = 100'000'000;  // how often to look for a replaced segment
  // Who may have written the segment: this user by name (rotahrsd's, default
  // the packaged "rotahrs") or the reader's own user; anyone else's segment,
  // or one that others may write (mode & 022), is refused as not ours
  // (docs/security.md: another local user planting a segment).
  std::string trusted_owner = ROTAHRS_SHM_DEFAULT_OWNER;
};

class SnapshotReader {
 public:
  // Never fails on a missing writer (read() reports it); throws
  // std::invalid_argument for an unusable name.
  explicit SnapshotReader(ReaderOptions options);
  ~SnapshotReader();
  SnapshotReader(const SnapshotReader&) = delete;
  SnapshotReader& operator=(const SnapshotReader&) = delete;

  // Copies the latest snapshot into `out` for kOk and kStale; fills `info`
  // whenever a segment is attached. Re-attaches after a writer restart.
  // Not thread-safe: one reader per thread. Never blocks, not even on a
  // FIFO at the name (refused as not ours: kVersionMismatch).
  ReadResult read(Snapshot& out, WriterInfo* info = nullptr);
  // The same for the core words only; the same results and reasons.
  ReadResult read(SnapshotCore& out, WriterInfo* info = nullptr);

  // Why the last read was not kOk, naming the file; empty after kOk.
  const std::string& reason() const noexcept { return reason_; }

  // Seqlock retries so far (a write overlapped a copy): contention, for tools and tests.
  std::uint64_t retries() const noexcept { return retries_; }

 private:
  struct Mapping;
  ReadResult attach();
  bool writer_alive() const;
  bool name_still_ours() const;
  ReadResult copy(Snapshot& out);
  ReadResult copy(SnapshotCore& out);
  // Seqlock read (Boehm 2012) of what load() takes from the payload.
  template <class Load>
  ReadResult seqlock_read(Load&& load);
  template <class Out>
  ReadResult checked_read(Out& out, WriterInfo* info);

  ReaderOptions options_;
  std::string shm_path_;  // "/<name>" for shm_open
  std::unique_ptr<Mapping> mapping_;
  std::int64_t last_identity_check_ns_ = 0;
  std::uint64_t retries_ = 0;
  std::uint64_t found_version_ = 0;  // layout version of the segment last attached (0: not ours)
  std::string reason_;
};

// A heartbeat further than this ahead of the reader's CLOCK_MONOTONIC was not
// written by a live writer on this computer: the reader reports no writer.
inline constexpr std::int64_t kHeartbeatFutureToleranceNs = 10'000'000;

// Where glibc keeps the object of shm_open("/<name>"): for messages and checks.
std::string segment_path(const std::string& name);

// Throws std::invalid_argument unless `name` is a usable segment name
// (1..200 characters, no '/').
void check_segment_name(const std::string& name);

}  // namespace rotahrs::ipc
