// tests/support/isolation.hpp: the domain claims hold against everyone else
// on the machine (a separate open + flock of the same file is refused while a
// claim lives), never hand out the ids kept for hand runs or the default
// domain, and free their id when they go; ShmSegment removes its name.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <vector>

#include "tests/support/isolation.hpp"

namespace {

using rotahrs::test::DdsDomain;
using rotahrs::test::ShmSegment;

// Whether someone holds the lock of `id`: what another process's claim would find.
bool held(int id) {
  const int fd = ::open(DdsDomain::lock_path(id).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  if (!locked) ::flock(fd, LOCK_UN);
  ::close(fd);
  return locked;
}

TEST(DdsDomainClaim, ClaimsAreDistinctHeldInRangeAndFreedWhenTheyGo) {
  std::vector<std::unique_ptr<DdsDomain>> claims;
  std::set<int> ids;
  for (int k = 0; k < 20; ++k) {
    claims.push_back(std::make_unique<DdsDomain>());
    const int id = claims.back()->id();
    EXPECT_TRUE(ids.insert(id).second) << "id " << id << " handed out twice";
    EXPECT_GE(id, 100);
    EXPECT_LE(id, 230);
    EXPECT_FALSE(id >= 150 && id <= 159) << id << " is kept for runs by hand";
    EXPECT_TRUE(held(id)) << "a claim on " << id << " that another process could take";
  }
  const int first = claims.front()->id();
  claims.clear();
  EXPECT_FALSE(held(first)) << "the claim on " << first << " outlived its object";
}

TEST(ShmSegmentGuard, RemovesTheSegmentWhenItGoes) {
  const std::string name = "rotahrs-test-guard-" + std::to_string(::getpid());
  {
    const ShmSegment guard(name);
    const int fd = ::shm_open(("/" + name).c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    ASSERT_GE(fd, 0);
    ::close(fd);
    EXPECT_EQ(::access(("/dev/shm/" + name).c_str(), F_OK), 0);
  }
  EXPECT_NE(::access(("/dev/shm/" + name).c_str(), F_OK), 0) << "/dev/shm/" << name << " is still there";
}

}  // namespace
