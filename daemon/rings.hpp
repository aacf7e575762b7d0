#pragma once
// Lock-free single-producer single-consumer rings between the daemon's
// threads. A full ring drops the new element and counts it: a real-time
// producer never blocks or allocates.
#include <atomic>
#include <cstddef>
#include <cstdint>

#include <boost/lockfree/spsc_queue.hpp>

namespace rotahrs::daemon {

template <typename T>
class Ring {
 public:
  explicit Ring(std::size_t capacity) : q_(capacity) {}
  // Producer side. False (and counted) when full.
  bool push(const T& v) {
    if (q_.push(v)) return true;
    overflows_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  // Consumer side.
  bool pop(T& v) { return q_.pop(v); }
  bool empty() const { return q_.read_available() == 0; }  // consumer side
  std::uint64_t overflows() const { return overflows_.load(std::memory_order_relaxed); }

 private:
  boost::lockfree::spsc_queue<T> q_;  // capacity fixed at run time, allocated once
  std::atomic<std::uint64_t> overflows_{0};
};

// What a real-time thread tells the housekeeping thread, which logs it.
// Fixed size: the text is a static string, the values are numbers.
struct Event {
  enum class Level : std::uint8_t { kInfo, kWarn, kError };
  std::int64_t t_ns = 0;
  Level level = Level::kInfo;
  const char* what = "";  // static string literal
  double a = 0.0, b = 0.0;
};

}  // namespace rotahrs::daemon
