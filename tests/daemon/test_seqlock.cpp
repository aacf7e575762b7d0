// Seqlocked<T> (daemon/seqlock.hpp) under a writer flat out on another
// thread: every copy a reader keeps is one whole store, never a mix.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/time.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "daemon/seqlock.hpp"

namespace rotahrs::daemon {
namespace {

struct Block {
  std::array<std::uint64_t, 12> words{};  // all equal to the store's number
};

bool whole(const Block& b) {
  for (std::uint64_t w : b.words)
    if (w != b.words[0]) return false;
  return true;
}

TEST(Seqlock, ReadersNeverKeepATornCopy) {
  Seqlocked<Block> shared;
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    Block b;
    for (std::uint64_t i = 1; !stop.load(std::memory_order_relaxed) && i < 50'000'000; ++i) {
      b.words.fill(i);
      shared.store(b);
      // Back to back, the stores leave a reader on a loaded machine no even
      // window at all (0 copies kept in 2 million tries was seen): now and
      // then let it in.
      if (i % 64 == 0) std::this_thread::yield();
    }
  });
  std::uint64_t kept = 0, refused = 0, torn = 0, last = 0;
  bool went_backwards = false;
  for (int k = 0; k < 2'000'000; ++k) {
    Block b;
    if (!shared.try_load(b, 4)) {
      ++refused;
      continue;
    }
    ++kept;
    if (!whole(b)) ++torn;
    went_backwards = went_backwards || b.words[0] < last;
    last = b.words[0];
  }
  const Block final_copy = shared.load();
  stop.store(true);
  writer.join();
  std::printf("seqlock: %llu copies kept, %llu attempts refused (a store overlapped), %llu torn\n",
              static_cast<unsigned long long>(kept), static_cast<unsigned long long>(refused),
              static_cast<unsigned long long>(torn));
  EXPECT_EQ(torn, 0U);
  EXPECT_FALSE(went_backwards) << "one writer: copies only move forward";
  EXPECT_GT(kept, 0U);
  EXPECT_TRUE(whole(final_copy));
}

// The same without depending on two threads being on two cores at once (on
// a loaded machine they rarely are, and a reader missing the second
// sequence check went unnoticed): the writer is a signal handler on the
// reader's own thread, so a store lands wherever the timer interrupts the
// reader, in the middle of its copy among other places. Such a copy must be
// refused, never kept; that some were refused shows stores did land mid-copy.
Seqlocked<Block>* g_interrupting = nullptr;
std::atomic<std::uint64_t> g_stores{0};

void store_from_the_signal(int) {
  Block b;
  b.words.fill(g_stores.fetch_add(1, std::memory_order_relaxed) + 1);
  g_interrupting->store(b);  // lock-free atomics only: async-signal-safe
}

TEST(Seqlock, AStoreInTheMiddleOfACopyIsNeverKept) {
  Seqlocked<Block> shared;
  g_interrupting = &shared;
  g_stores = 0;
  struct sigaction sa {};
  sa.sa_handler = store_from_the_signal;
  sa.sa_flags = SA_RESTART;
  ASSERT_EQ(sigaction(SIGALRM, &sa, nullptr), 0);
  const itimerval every_50_us{{0, 50}, {0, 50}};
  ASSERT_EQ(setitimer(ITIMER_REAL, &every_50_us, nullptr), 0);
  std::uint64_t kept = 0, refused = 0, torn = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while ((refused < 100 || g_stores.load() < 2000) && std::chrono::steady_clock::now() < until) {
    for (int k = 0; k < 1000; ++k) {
      Block b;
      if (!shared.try_load(b, 1)) {
        ++refused;
        continue;
      }
      ++kept;
      if (!whole(b)) ++torn;
    }
  }
  const itimerval off{};
  setitimer(ITIMER_REAL, &off, nullptr);
  signal(SIGALRM, SIG_DFL);
  std::printf("seqlock under a signal-handler writer: %llu stores, %llu copies kept, %llu refused, %llu torn\n",
              static_cast<unsigned long long>(g_stores.load()), static_cast<unsigned long long>(kept),
              static_cast<unsigned long long>(refused), static_cast<unsigned long long>(torn));
  EXPECT_EQ(torn, 0U);
  EXPECT_GT(refused, 0U) << "no store landed in a copy: the test saw nothing";
  EXPECT_GT(kept, 0U);
}

}  // namespace
}  // namespace rotahrs::daemon
