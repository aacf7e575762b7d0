// Seqlocked<T> (daemon/seqlock.hpp) under a writer flat out on another
// thread: every copy a reader keeps is one whole store, never a mix.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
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

}  // namespace
}  // namespace rotahrs::daemon
