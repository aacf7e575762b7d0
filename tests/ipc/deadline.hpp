#pragma once
// Bounds a test step that must not block (an open of a FIFO, say): if it is
// still running after `seconds`, the test process says what hung and exits
// 124, so a regression fails the test instead of hanging CI.
#include <signal.h>
#include <unistd.h>

#include <cstring>

namespace rotahrs::ipc::test {

class Deadline {
 public:
  Deadline(unsigned seconds, const char* what) {
    what_ = what;
    struct sigaction sa {};
    sa.sa_handler = &expired;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGALRM, &sa, &old_);
    alarm(seconds);
  }
  ~Deadline() {
    alarm(0);
    sigaction(SIGALRM, &old_, nullptr);
  }
  Deadline(const Deadline&) = delete;
  Deadline& operator=(const Deadline&) = delete;

 private:
  static void expired(int) {
    constexpr char kPrefix[] = "deadline passed, still blocked in: ";
    [[maybe_unused]] ssize_t n = ::write(STDERR_FILENO, kPrefix, sizeof kPrefix - 1);
    n = ::write(STDERR_FILENO, what_, std::strlen(what_));
    n = ::write(STDERR_FILENO, "\n", 1);
    _exit(124);
  }
  static inline const char* what_ = "";
  struct sigaction old_ {};
};

}  // namespace rotahrs::ipc::test
