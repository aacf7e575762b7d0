#pragma once
// What keeps one test run apart from another on the same machine, and from a
// rotahrsd that runs there (the demo, the vehicle):
//
// - DdsDomain: a DDS domain id no other test on this machine holds while this
//   object lives. It is claimed with flock() on /tmp/rotahrs-test-dds-domain-
//   <id>.lock (always /tmp, whatever TMPDIR says, so two runs with different
//   temporary directories still see each other's claims); the kernel drops
//   the claim when the object goes or the process dies, so a crashed test
//   leaves nothing to clean up. The lock files stay (removing one could let
//   two claimants lock two different files of one name).
//   The ids are 100-149 and 160-230: never 0 (the default domain, where a live
//   rotahrsd takes commands), 150-159 are kept for runs by hand, and Cyclone's
//   port mapping (7400 + 250 * id + 10 + 2 * participant index, with the
//   loopback configuration's MaxAutoParticipantIndex 40) stays below 65536 up
//   to id 232.
// - ShmSegment: removes a shared-memory segment name when it goes, for the
//   segments a test or the rotahrsd it spawned creates (rotahrsd leaves its
//   segment behind on exit by design, for readers to see "not running").
//
// A claim is made on one thread and released on the one that owns the object.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

namespace rotahrs::test {

class DdsDomain {
 public:
  static constexpr int kFirst = 100, kLast = 230, kHandFirst = 150, kHandLast = 159;

  DdsDomain() {
    // Start at a place that differs between processes, so parallel tests
    // rarely try the same file first; then walk the whole range once.
    static std::atomic<unsigned> calls{0};
    const unsigned span = kLast - kFirst + 1;
    const unsigned start = (static_cast<unsigned>(::getpid()) * 7919U + calls++ * 31U) % span;
    for (unsigned k = 0; k < span; ++k) {
      const int id = kFirst + static_cast<int>((start + k) % span);
      if (id >= kHandFirst && id <= kHandLast) continue;
      const std::string path = lock_path(id);
      int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
      if (fd < 0 && errno == EACCES) fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);  // another user's file
      if (fd < 0) continue;
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
        id_ = id;
        fd_ = fd;
        return;
      }
      ::close(fd);
    }
    throw std::runtime_error("no free test DDS domain in " + std::to_string(kFirst) + "-" + std::to_string(kLast) +
                             ": every /tmp/rotahrs-test-dds-domain-<id>.lock is held");
  }
  ~DdsDomain() {
    if (fd_ >= 0) ::close(fd_);  // releases the flock
  }
  DdsDomain(const DdsDomain&) = delete;
  DdsDomain& operator=(const DdsDomain&) = delete;

  int id() const { return id_; }
  std::string str() const { return std::to_string(id_); }

  static std::string lock_path(int id) { return "/tmp/rotahrs-test-dds-domain-" + std::to_string(id) + ".lock"; }

 private:
  int id_ = -1;
  int fd_ = -1;
};

class ShmSegment {
 public:
  explicit ShmSegment(std::string name) : name_(std::move(name)) {}
  ~ShmSegment() {
    if (!name_.empty()) ::shm_unlink(("/" + name_).c_str());  // ENOENT: never created, fine
  }
  ShmSegment(const ShmSegment&) = delete;
  ShmSegment& operator=(const ShmSegment&) = delete;

  const std::string& name() const { return name_; }
  operator const std::string&() const { return name_; }

 private:
  std::string name_;
};

}  // namespace rotahrs::test
