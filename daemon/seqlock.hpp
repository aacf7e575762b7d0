#pragma once
// A value shared by one writer thread with lock-free readers (docs/design.md
// sec. 13.1): the writer makes the sequence odd, stores the value as 8-byte
// atomic words (relaxed, between fences) and makes it even again; a reader
// copies the words and keeps the copy only if the sequence was even and
// unchanged around it. Never allocates, never blocks the writer.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace rotahrs::daemon {

template <class T>
class Seqlocked {
  static_assert(std::is_trivially_copyable_v<T> && sizeof(T) % 8 == 0, "copied as whole 8-byte words");

 public:
  explicit Seqlocked(const T& initial = T{}) { store(initial); }
  Seqlocked(const Seqlocked&) = delete;
  Seqlocked& operator=(const Seqlocked&) = delete;

  // Writer thread only.
  void store(const T& value) noexcept {
    // memcpy, not bit_cast: T may have padding, whose bytes are copied as they are.
    Words w{};
    std::memcpy(w.data(), static_cast<const void*>(&value), sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(w[i], std::memory_order_relaxed);
    seq_.store(s + 2, std::memory_order_release);
  }

  // Up to `attempts` tries; false (out untouched) while writes kept
  // overlapping. For a real-time reader whose writer may be preempted mid-store.
  bool try_load(T& out, unsigned attempts) const noexcept {
    Words w;
    for (unsigned a = 0; a < attempts; ++a) {
      const std::uint64_t s0 = seq_.load(std::memory_order_acquire);
      if (s0 & 1u) continue;
      for (std::size_t i = 0; i < kWords; ++i) w[i] = words_[i].load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) != s0) continue;
      std::memcpy(static_cast<void*>(&out), w.data(), sizeof(T));
      return true;
    }
    return false;
  }

  // Retries until consistent: for readers whose writer is itself a real-time
  // thread that finishes a store in nanoseconds.
  T load() const noexcept {
    T out;
    while (!try_load(out, 1000)) {
    }
    return out;
  }

 private:
  static constexpr std::size_t kWords = sizeof(T) / 8;
  using Words = std::array<std::uint64_t, kWords>;
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

}  // namespace rotahrs::daemon
