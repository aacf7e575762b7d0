#pragma once
// The NMEA 0183 output (docs/nmea.md) as an OutputSink on the publisher
// thread: at nmea.rate_hz on the record clock, one epoch of sentences
// (format_nmea_epoch) to a UDP peer (one datagram per epoch) and/or a serial
// device. Both are non-blocking: a full socket or tty buffer drops the epoch
// and counts it, never a part of a sentence; a send error is logged (the
// first, then every 100th) and counted, never fatal. Nothing here runs on a
// real-time thread.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "daemon/backends.hpp"
#include "daemon/config.hpp"

namespace rotahrs::daemon {

// One byte stream or datagram peer. send() never blocks.
class NmeaTransport {
 public:
  virtual ~NmeaTransport() = default;
  enum class Result { kSent, kDropped, kError };
  virtual Result send(const std::string& epoch) = 0;
  virtual const std::string& name() const = 0;
  virtual const std::string& last_error() const = 0;
};

// UDP to one IPv4 unicast peer "a.b.c.d:port" (connected socket, SOCK_NONBLOCK).
// Throws std::runtime_error naming the address.
std::unique_ptr<NmeaTransport> make_udp_transport(const std::string& address);
// A tty opened O_NONBLOCK|O_NOCTTY, raw 8N1 at `baud`, CLOCAL (no modem
// lines). A partial write keeps the rest and finishes it before the next
// epoch, so sentences never interleave. Throws std::runtime_error naming the device.
std::unique_ptr<NmeaTransport> make_serial_transport(const std::string& device, int baud);

class NmeaSink : public OutputSink {
 public:
  // Opens the transports of `settings` (throws std::runtime_error naming the key).
  explicit NmeaSink(const NmeaSettings& settings);
  // For tests: given transports.
  NmeaSink(const NmeaSettings& settings, std::vector<std::unique_ptr<NmeaTransport>> transports);

  void on_output(const NavOutput& out, const DaemonStatus& status) override;
  std::int64_t next_record_due_ns() const override { return next_ns_; }
  void add_counters(DaemonCounters& counters) const override { counters.nmea = counts_; }

  const NmeaCounts& counts() const { return counts_; }

 private:
  NmeaSettings settings_;
  std::vector<std::unique_ptr<NmeaTransport>> transports_;
  std::int64_t period_ns_;
  std::int64_t next_ns_ = 0;  // record time of the next epoch
  NmeaCounts counts_;
};

// True when `settings` names at least one transport.
inline bool nmea_enabled(const NmeaSettings& s) { return !s.udp_address.empty() || !s.serial_device.empty(); }

}  // namespace rotahrs::daemon
