#pragma once
// The first output sink: one attitude log line per interval (until the
// outputs issue supplies `rotahrs watch`). With a truth source (the
// simulator) the line also shows the error against truth.
#include <cstdint>

#include "daemon/backends.hpp"

namespace rotahrs::daemon {

class LogLineSink : public OutputSink {
 public:
  LogLineSink(double interval_s, const TruthSource* truth)
      : interval_ns_(static_cast<std::int64_t>(interval_s * 1e9)), truth_(truth) {}
  void on_output(const NavOutput& out, const DaemonStatus& status) override;
  std::int64_t next_record_due_ns() const override { return last_ns_ + interval_ns_; }
  void on_state(const DaemonStatus& status) override;

 private:
  std::int64_t interval_ns_;
  const TruthSource* truth_;
  std::int64_t last_ns_ = 0;
};

}  // namespace rotahrs::daemon
